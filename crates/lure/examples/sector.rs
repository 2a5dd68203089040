//! Absolute stability of the chapter's Example 3 loop for its element's sector [0, 1]: the
//! report `lure sector examples/example3-saturation.toml` prints.

use std::path::Path;

fn main() -> Result<(), lure::Error> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/example3-saturation.toml");
    let lp = lure::io::read_loop(&file)?;
    print!("{}", lure::absolute_stability(&lp, None)?);
    Ok(())
}
