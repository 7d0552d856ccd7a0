#![no_main]
//! libFuzzer entry of the `akhter` target ([`joint_limits_fuzz::akhter`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::akhter(data));
