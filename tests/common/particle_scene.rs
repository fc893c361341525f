//! The small particle scene of the BPM run and scene tests: a 24 × 12 mm notched beam of disks
//! with radii 0.3–0.4 mm from a 150-disk cell (a few hundred disks, genesis in about a second;
//! floaters: the default, fewer than 2 contacts).

/// The scene at the CMOD `rate`, with `max_steps` when given and a `.vtu` every `vtk_every`
/// rows of 100 steps.
pub fn small_particle_beam(rate: &str, max_steps: Option<usize>, vtk_every: usize) -> String {
    let max_steps = max_steps.map_or(String::new(), |n| format!("max_steps = {n}\n"));
    format!(
        r#"title = "small particle beam"
thickness = "10 mm"

[particles]
r_min = "0.3 mm"
r_max = "0.4 mm"
seed = 7
density = "2650 kg/m3"

[particles.beam]
length = "24 mm"
height = "12 mm"
span = "20 mm"
notch_length = "3.44 mm"
notch_width = "2 mm"
pin_radius = "2 mm"
support_radius = "2 mm"

[particles.genesis]
pressure = "10 MPa"
cell_particles = 150

[particles.law]
kn = "10 GPa"
ks = "2.5 GPa"
nb = "0.5 N/mm"
sb = "5 N/mm"
knp = "0.05 GPa"
friction = 0.5

[analysis]
control = "cmod"
rate = "{rate}"
{max_steps}
[output]
record_every = 100
vtk_every = {vtk_every}
"#
    )
}
