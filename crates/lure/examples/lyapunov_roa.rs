//! Lyapunov methods from files: $\dot V$ for $V = x_1^2 + x_2^2$ along the chapter's Example 5
//! (the report `lure vdot examples/example5-cubic-damping.toml --v 'x1^2 + x2^2'` prints), and
//! a certified region of attraction of the reversed Van der Pol oscillator's origin (the report
//! `lure roa examples/vdp-reversed.toml` prints).

use std::path::Path;

fn main() -> Result<(), lure::Error> {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let cubic = lure::io::read_system(&examples.join("example5-cubic-damping.toml"))?;
    print!("{}", lure::vdot(&cubic, "x1^2 + x2^2")?);
    let vdp = lure::io::read_system(&examples.join("vdp-reversed.toml"))?;
    print!("{}", lure::roa(&vdp)?);
    Ok(())
}
