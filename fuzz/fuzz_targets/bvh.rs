#![no_main]
//! libFuzzer entry of the `bvh` target ([`joint_limits_fuzz::bvh`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::bvh(data));
