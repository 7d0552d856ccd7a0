#![no_main]
//! libFuzzer entry of the `cmu_expmap` target ([`joint_limits_fuzz::cmu_expmap`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::cmu_expmap(data));
