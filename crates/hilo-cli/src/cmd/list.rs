//! `hilo list`: what is built in.

use anyhow::Result;
use hilo_model::robots;

/// Prints the robots table.
pub fn run() -> Result<()> {
    println!("robots:");
    println!("  {:<6} {:>9} {:>7} {:>16} {:>6}", "name", "mass [kg]", "joints", "standing h [m]", "legs");
    for name in robots::ROBOTS {
        let m = robots::by_name(name)?;
        let legs: Vec<_> = m.legs.iter().map(|l| l.name.as_str()).collect();
        println!("  {:<6} {:>9.3} {:>7} {:>16.4} {:>6}", m.name, m.total_mass(), m.nj(), m.standing_height, legs.join(","));
    }
    Ok(())
}
