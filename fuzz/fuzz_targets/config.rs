//! A configuration file (TOML) as `--config` reads it: never a panic, and a configuration it
//! accepts writes a `config.toml` that reads back to the same configuration (what `--resume`
//! and a repeated run rely on). Texts that name files (`*_file` keys) are left out: reading the
//! fuzzer's paths (standard input among them) is not the parser's business.
#![no_main]

use evoswarm::swarm::config::Layers;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    if text.contains("_file") {
        return;
    }
    let layers = Layers {
        file: Some(("fuzz.toml".into(), text.into())),
        ..Layers::default()
    };
    if let Ok(cfg) = layers.build() {
        let again = Layers {
            file: Some(("config.toml".into(), cfg.to_toml())),
            ..Layers::default()
        }
        .build()
        .expect("a written config.toml reads back");
        assert_eq!(again.to_toml(), cfg.to_toml());
    }
});
