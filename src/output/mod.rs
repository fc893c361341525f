//! Output files: VTK fields (`vtk`, serialised by `vtu_xml`), the load–CMOD curve (`curve`),
//! the HTML report (`report`) and its SVG charts (`chart`, the one chart layer), all written
//! atomically (`atomic`); `xml` escapes text for all of them.

pub mod atomic;
pub mod chart;
pub mod curve;
pub mod report;
pub mod vtk;
pub mod vtu_xml;
pub mod xml;
