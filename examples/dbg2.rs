use grit::fluid::validate::*;
fn main() {
    let a: Vec<usize> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let r = radial_darcy(&RadialDarcySetup { n_theta: a[0], n_radial: a[1], ..Default::default() }).unwrap();
    println!("{} {} err {:.4e} np {}", a[0], a[1], r.max_rel_error, r.n_particles);
}
