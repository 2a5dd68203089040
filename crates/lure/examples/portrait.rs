//! The phase portrait of the Van der Pol oscillator from its file: the report
//! `lure portrait examples/van-der-pol.toml` prints, and the figure's size.

use std::path::Path;

fn main() -> Result<(), lure::Error> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/van-der-pol.toml");
    let system = lure::io::read_system(&file)?;
    let report = lure::portrait(&system, 64)?;
    print!("{report}");
    eprintln!("{}: {} bytes of SVG", report.figure().name, report.figure().svg.len());
    Ok(())
}
