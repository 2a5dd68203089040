//! A certified region of attraction of the origin of the chapter's Example 5 (cubic damping):
//! the report `lure roa examples/example5-cubic-damping.toml` prints.

use std::path::Path;

fn main() -> Result<(), lure::Error> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/example5-cubic-damping.toml");
    let system = lure::io::read_system(&file)?;
    print!("{}", lure::roa(&system)?);
    Ok(())
}
