//! Output files: VTK fields (`vtk`, serialised by `vtu_xml`), the HTML report (`report`) and its
//! SVG charts (`chart`, the one chart layer), all written atomically ([`crate::atomic_file`]);
//! `xml` escapes text for all of them. The bonded particle model's fields: `particles_vtu`
//! (particle and bond `.vtu`, their `.pvd`) and `breakage_table` (the rows of `breakage.csv`).

pub mod breakage_table;
pub mod chart;
pub mod particles_vtu;
pub mod report;
pub mod vtk;
pub mod vtu_xml;
pub mod xml;
