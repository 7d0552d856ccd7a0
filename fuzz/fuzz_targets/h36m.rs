#![no_main]
//! libFuzzer entry of the `h36m` target ([`joint_limits_fuzz::h36m`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::h36m(data));
