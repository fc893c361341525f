//! Output files: VTK fields (`vtk`, serialised by `vtu_xml`), the HTML report (`report`) and its
//! SVG charts (`chart`, the one chart layer), all written atomically ([`crate::atomic_file`]);
//! `xml` escapes text for all of them.

pub mod chart;
pub mod report;
pub mod vtk;
pub mod vtu_xml;
pub mod xml;
