//! Regenerates the JSON preset files under `crates/dh/presets/` from `kinedec_dh::presets`
//! (`cargo run -p kinedec-dh --example write_presets`); a test keeps the two equal.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    std::fs::create_dir_all(&dir)?;
    let mut names: Vec<String> = kinedec_dh::presets::NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.extend(
        [
            "paper-arm-5",
            "paper-arm-8",
            "paper-arm-12",
            "paper-gmm-arm-8",
        ]
        .map(String::from),
    );
    for name in names {
        let robot = kinedec_dh::presets::by_name(&name)?;
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, robot.to_json_string() + "\n")?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
