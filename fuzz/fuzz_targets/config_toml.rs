//! The config loader on arbitrary TOML text: never panics; an accepted
//! config is valid and survives a dump and reload unchanged.
#![no_main]

use hexacue_common::config::Config;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(cfg) = Config::from_toml_str(text) {
        assert!(cfg.validate().is_ok());
        let back = Config::from_toml_str(&cfg.to_toml_string()).expect("a dump reloads");
        assert_eq!(back, cfg);
    }
});
