//! A DEM snapshot (src/dem/snapshot.rs) written and read back continues bit-identically: the
//! state it keeps is the whole state.
use grit::dem::snapshot::{load, save};
use grit::setup::native_from_case;
use grit::validate::dem::two_body_case;

#[test]
fn snapshot_round_trip_continues_bit_identically() {
    let case = two_body_case(1e-4, Some(1.2e-4), 40.0, 0.5, 0.3, 0.1, false);
    let (mut a, _, _) = native_from_case(&case).unwrap();
    a.advance(200).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.bin");
    save(&a, &path).unwrap();
    let mut b = load(&path).unwrap();
    a.advance(500).unwrap();
    b.advance(500).unwrap();
    assert_eq!(
        format!("{:?}", a.particles.x),
        format!("{:?}", b.particles.x)
    );
    assert_eq!(a.time.to_bits(), b.time.to_bits());
}
