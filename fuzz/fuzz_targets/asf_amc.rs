#![no_main]
//! libFuzzer entry of the `asf_amc` target ([`joint_limits_fuzz::asf_amc`]).

libfuzzer_sys::fuzz_target!(|data: &[u8]| joint_limits_fuzz::asf_amc(data));
