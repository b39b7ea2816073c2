//! The `vehicle-agent` command line's subcommands, each a thin front over the library: argument
//! parsing and files in, calls into the simulator, the autonomy or the harness, files out.

pub mod control;
pub mod sim;
pub mod simulate;
pub mod sss;
pub mod sss_bench;
pub mod sss_real;
