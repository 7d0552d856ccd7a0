#![no_main]
//! libFuzzer entry of the `model` target ([`joint_limits_fuzz::model`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::model(data));
