pub mod bbar;
pub mod continuum;
pub mod interface_cell;
