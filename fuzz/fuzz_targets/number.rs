#![no_main]
//! libFuzzer entry of the `number` target ([`joint_limits_fuzz::number`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::number(data));
