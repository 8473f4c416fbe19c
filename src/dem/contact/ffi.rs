//! The contact kernel's C ABI (declared in liggghts-ext/grit_kernel.h). liggghts-ext's
//! `model grit` calls it for every contact LIGGGHTS finds, so LIGGGHTS and the native kernel
//! evaluate one source of the contact maths. build.rs compiles this folder alone into the
//! static library liggghts-ext links; the native kernel calls the Rust functions directly.
//!
//! A contact's history is `HISTORY_LEN` doubles of LIGGGHTS's contact history: the state's
//! code, sqrt(a), delta_break and the tangential spring xi (3, negated for the partner).
use super::{ContactHistory, ContactLaw, ContactState, Kinematics, NormalModel};

pub const HISTORY_LEN: usize = 6;
/// Where each history value sits.
pub const HISTORY_STATE: usize = 0;
pub const HISTORY_SQRT_A: usize = 1;
pub const HISTORY_DELTA_BREAK: usize = 2;
pub const HISTORY_XI: usize = 3;
/// Version of this interface (grit_kernel.h says which it declares).
pub const ABI_VERSION: i32 = 1;

/// One contact seen from body i, in grit's conventions.
#[repr(C)]
pub struct Contact {
    /// Unit normal from i towards j (or the wall).
    pub n: [f64; 3],
    /// Overlap [m], positive in compression.
    pub delta: f64,
    /// Velocity of i's contact point relative to j's [m/s].
    pub v_rel: [f64; 3],
    /// R* and m* (a wall: R_i, m_i).
    pub r_eff: f64,
    pub m_eff: f64,
}

/// The force on body i, n x F_t (each body's torque is its lever arm times this) and the
/// elastic normal force.
#[repr(C)]
pub struct Force {
    pub f: [f64; 3],
    pub m: [f64; 3],
    pub f_el: f64,
}

fn load(v: &[f64; HISTORY_LEN]) -> ContactHistory {
    ContactHistory {
        state: ContactState::from_code(v[HISTORY_STATE] as u8).unwrap_or_default(),
        sqrt_a: v[HISTORY_SQRT_A],
        xi: [v[HISTORY_XI], v[HISTORY_XI + 1], v[HISTORY_XI + 2]],
        delta_break: v[HISTORY_DELTA_BREAK],
    }
}

fn store(h: &ContactHistory, v: &mut [f64; HISTORY_LEN]) {
    v[HISTORY_STATE] = h.state as u8 as f64;
    v[HISTORY_SQRT_A] = h.sqrt_a;
    v[HISTORY_DELTA_BREAK] = h.delta_break;
    v[HISTORY_XI..].copy_from_slice(&h.xi);
}

#[no_mangle]
pub extern "C" fn grit_kernel_abi_version() -> i32 {
    ABI_VERSION
}

/// The law of normal model `model` (an id of `NormalModel`) for Y*, G*, w, mu and LIGGGHTS's
/// damping ratio beta; null for an id no model has. Free it with `grit_kernel_law_free`.
#[no_mangle]
pub extern "C" fn grit_kernel_law_new(
    model: u32,
    y_eff: f64,
    g_eff: f64,
    w: f64,
    mu: f64,
    beta: f64,
) -> *mut ContactLaw {
    match NormalModel::from_id(model) {
        Some(m) => Box::into_raw(Box::new(ContactLaw::new(m, y_eff, g_eff, w, mu, beta))),
        None => std::ptr::null_mut(),
    }
}

/// # Safety
/// `law` is null or came from `grit_kernel_law_new` and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn grit_kernel_law_free(law: *mut ContactLaw) {
    if !law.is_null() {
        drop(Box::from_raw(law));
    }
}

/// The force of one contact with `law` (`cemented`: whether cementation has happened for
/// this pair of bodies), advancing its history when `update` != 0 (else the history is
/// read only). Returns 1 when the contact is closed after this step (`out` set), 0 when it
/// is open (then `out` is untouched and, with `update`, the history cleared).
///
/// # Safety
/// `law` from `grit_kernel_law_new`; `c`, `out` valid; `hist` points to `HISTORY_LEN` doubles.
#[no_mangle]
pub unsafe extern "C" fn grit_kernel_force(
    law: *const ContactLaw,
    cemented: i32,
    c: *const Contact,
    hist: *mut f64,
    dt: f64,
    update: i32,
    out: *mut Force,
) -> i32 {
    let mut law = *law;
    law.cemented = cemented != 0;
    let c = &*c;
    let v = &mut *(hist as *mut [f64; HISTORY_LEN]);
    let mut h = load(v);
    if law.cemented {
        // A contact cementation did not reach when it happened (another rank's, a wall's).
        law.normal.cement(&mut h);
    }
    let pc = law.constants(c.r_eff, c.m_eff);
    let kin = Kinematics {
        n: c.n,
        delta: c.delta,
        r_eff: pc.r_eff,
        inv_r_eff: pc.inv_r_eff,
        damp_n: pc.damp_n,
        v_rel: c.v_rel,
    };
    let force = law.force(&kin, &mut h, dt);
    if update != 0 {
        store(&h, v);
    }
    match force {
        Some(f) => {
            *out = Force {
                f: f.f,
                m: f.m,
                f_el: f.f_el,
            };
            1
        }
        None => 0,
    }
}

/// Cementation of one contact with normal model `model`: what `NormalModel::cement` does.
///
/// # Safety
/// `hist` points to `HISTORY_LEN` doubles.
#[no_mangle]
pub unsafe extern "C" fn grit_kernel_cement(model: u32, hist: *mut f64) {
    if let Some(m) = NormalModel::from_id(model) {
        let v = &mut *(hist as *mut [f64; HISTORY_LEN]);
        let mut h = load(v);
        m.cement(&mut h);
        store(&h, v);
    }
}

/// Put a closed contact in state `state` (a `ContactState` code): 1 when set, 0 when the
/// contact is open or the model has no such state, -1 for an unknown model or state.
///
/// # Safety
/// `hist` points to `HISTORY_LEN` doubles.
#[no_mangle]
pub unsafe extern "C" fn grit_kernel_set_state(model: u32, hist: *mut f64, state: i32) -> i32 {
    let (Some(m), Some(s)) = (
        NormalModel::from_id(model),
        u8::try_from(state).ok().and_then(ContactState::from_code),
    ) else {
        return -1;
    };
    let v = &mut *(hist as *mut [f64; HISTORY_LEN]);
    let mut h = load(v);
    if h.state == ContactState::Open {
        return 0;
    }
    let set = m.set_state(&mut h, s);
    store(&h, v);
    set as i32
}

#[cfg(all(test, not(grit_kernel)))]
mod tests {
    use super::*;

    /// The header liggghts-ext compiles against declares this interface: its version and
    /// history layout are the ones above (a changed layout would misread every contact).
    #[test]
    fn header_matches_the_interface() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/liggghts-ext/grit_kernel.h");
        let text = std::fs::read_to_string(path).unwrap();
        let define = |name: &str| -> i64 {
            let line = text
                .lines()
                .find(|l| l.starts_with(&format!("#define {name} ")))
                .unwrap_or_else(|| panic!("{name} missing from grit_kernel.h"));
            line.split_whitespace().nth(2).unwrap().parse().unwrap()
        };
        assert_eq!(define("GRIT_KERNEL_ABI_VERSION"), ABI_VERSION as i64);
        assert_eq!(define("GRIT_KERNEL_HISTORY_LEN"), HISTORY_LEN as i64);
        assert_eq!(define("GRIT_KERNEL_STATE"), HISTORY_STATE as i64);
        assert_eq!(define("GRIT_KERNEL_SQRT_A"), HISTORY_SQRT_A as i64);
        assert_eq!(
            define("GRIT_KERNEL_DELTA_BREAK"),
            HISTORY_DELTA_BREAK as i64
        );
        assert_eq!(define("GRIT_KERNEL_XI"), HISTORY_XI as i64);
        for (name, s) in [
            ("GRIT_KERNEL_OPEN", ContactState::Open),
            ("GRIT_KERNEL_ADHESIVE", ContactState::Adhesive),
            ("GRIT_KERNEL_BOND", ContactState::Bond),
            ("GRIT_KERNEL_HERTZ", ContactState::Hertz),
        ] {
            assert_eq!(define(name), s as i64);
        }
        for m in NormalModel::ALL {
            let name = format!("GRIT_KERNEL_MODEL_{}", m.name().to_uppercase());
            assert_eq!(define(&name), *m as i64);
        }
    }

    /// Through the C ABI a contact gets the force `ContactLaw::force` gives it, bit for bit,
    /// over a bond's whole life (an independent check of the history's round trip).
    #[test]
    fn abi_force_is_the_law_force() {
        for model in NormalModel::ALL {
            let law = ContactLaw::of_material(*model, 7e10, 0.3, 0.5, 0.3, 40.0);
            let ptr = grit_kernel_law_new(*model as u32, law.y_eff, law.g_eff, 40.0, 0.3, {
                let l = 0.5f64.ln();
                l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
            });
            let (r_eff, m_eff) = (5e-5, 1e-9);
            let pc = law.constants(r_eff, m_eff);
            let mut h = ContactHistory::default();
            let mut v = [0.0; HISTORY_LEN];
            for k in 0..400 {
                let delta = 2e-7 * (1.0 - (k as f64 * 0.02).cos()) - 8e-8;
                let n = [0.6, 0.0, 0.8];
                let v_rel = [1e-3 * (k as f64).sin(), 2e-3, -1e-3];
                let cemented = k >= 100;
                let mut l = law;
                if k == 100 {
                    model.cement(&mut h);
                    unsafe { grit_kernel_cement(*model as u32, v.as_mut_ptr()) };
                }
                l.cemented = cemented;
                let kin = Kinematics {
                    n,
                    delta,
                    r_eff,
                    inv_r_eff: pc.inv_r_eff,
                    damp_n: pc.damp_n,
                    v_rel,
                };
                let want = l.force(&kin, &mut h, 1e-8);
                let c = Contact {
                    n,
                    delta,
                    v_rel,
                    r_eff,
                    m_eff,
                };
                let mut out = Force {
                    f: [0.0; 3],
                    m: [0.0; 3],
                    f_el: 0.0,
                };
                let got = unsafe {
                    grit_kernel_force(ptr, cemented as i32, &c, v.as_mut_ptr(), 1e-8, 1, &mut out)
                };
                assert_eq!(got == 1, want.is_some(), "{model:?} step {k}");
                if let Some(w) = want {
                    assert_eq!((w.f, w.m, w.f_el), (out.f, out.m, out.f_el));
                }
                assert_eq!(load(&v), h);
            }
            unsafe { grit_kernel_law_free(ptr) };
        }
    }
}
