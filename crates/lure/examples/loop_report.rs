//! The chapter's Example 3 (unit saturation before 12/(s(s+1)(s+2))) from its file: the report
//! `lure analyze examples/example3-saturation.toml` prints.

use std::path::Path;

fn main() -> Result<(), lure::Error> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/example3-saturation.toml");
    let lp = lure::io::read_loop(&file)?;
    print!("{}", lure::analyze(&lp)?);
    Ok(())
}
