//! Rules of the case file. Each error names the key, the value and the rule.
use super::{Case, Container, Stage};
use crate::error::{GritError, Result};

fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(GritError::invalid(key, v, "must be a finite number > 0"))
    }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64, rule: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(GritError::invalid(key, v, rule))
    }
}

pub fn validate(case: &Case) -> Result<()> {
    let m = &case.material;
    positive("material.youngs_modulus", m.youngs_modulus)?;
    in_range(
        "material.poisson_ratio",
        m.poisson_ratio,
        0.0,
        0.4999,
        "must be in [0, 0.5)",
    )?;
    positive("material.density", m.density)?;
    if !(m.restitution > 0.0 && m.restitution <= 1.0) {
        return Err(GritError::invalid(
            "material.restitution",
            m.restitution,
            "must be in (0, 1]",
        ));
    }
    in_range(
        "material.friction",
        m.friction,
        0.0,
        10.0,
        "must be in [0, 10]",
    )?;
    in_range(
        "material.surface_energy",
        m.surface_energy,
        0.0,
        1e6,
        "must be in [0, 1e6] J/m^2",
    )?;

    let p = &case.particles;
    if p.classes.is_empty() && p.list.is_empty() {
        return Err(GritError::invalid(
            "particles",
            "{}",
            "give size classes (particles.classes) or an explicit list (particles.list)",
        ));
    }
    if !p.classes.is_empty() && !p.list.is_empty() {
        return Err(GritError::invalid(
            "particles",
            "classes and list",
            "give either particles.classes or particles.list, not both",
        ));
    }
    for (i, c) in p.classes.iter().enumerate() {
        positive(&format!("particles.classes[{i}].diameter"), c.diameter)?;
        match (c.count, c.mass_fraction) {
            (Some(_), Some(_)) => {
                return Err(GritError::invalid(
                    format!("particles.classes[{i}]"),
                    "count and mass_fraction",
                    "give count or mass_fraction, not both",
                ))
            }
            (None, None) => {
                return Err(GritError::invalid(
                    format!("particles.classes[{i}]"),
                    "{}",
                    "needs count or mass_fraction",
                ))
            }
            (None, Some(f)) => {
                in_range(
                    &format!("particles.classes[{i}].mass_fraction"),
                    f,
                    0.0,
                    1.0,
                    "must be in [0, 1]",
                )?;
                match p.total_mass {
                    Some(tm) => positive("particles.total_mass", tm)?,
                    None => {
                        return Err(GritError::invalid(
                            format!("particles.classes[{i}].mass_fraction"),
                            f,
                            "needs particles.total_mass",
                        ))
                    }
                }
            }
            (Some(_), None) => {}
        }
    }
    for (i, s) in p.list.iter().enumerate() {
        positive(&format!("particles.list[{i}].radius"), s.radius)?;
        for v in s
            .position
            .iter()
            .chain(&s.velocity)
            .chain(&s.angular_velocity)
        {
            if !v.is_finite() {
                return Err(GritError::invalid(
                    format!("particles.list[{i}]"),
                    v,
                    "position and velocities must be finite",
                ));
            }
        }
        motion(case, i, s)?;
    }
    if case.class_counts().iter().sum::<u64>() + p.list.len() as u64 == 0 {
        return Err(GritError::invalid(
            "particles",
            0,
            "the case holds no particles",
        ));
    }

    match &case.container {
        Container::Cylinder { diameter, height } => {
            positive("container.diameter", *diameter)?;
            positive("container.height", *height)?;
            if *diameter <= 2.0 * case.max_radius() {
                return Err(GritError::invalid(
                    "container.diameter",
                    diameter,
                    "must exceed the largest particle diameter",
                ));
            }
        }
        Container::Box { min, max } => {
            for k in 0..3 {
                if !(max[k] > min[k]) {
                    return Err(GritError::invalid(
                        format!("container.max[{k}]"),
                        max[k],
                        "must be > container.min",
                    ));
                }
            }
        }
        Container::None => {}
    }

    let d = &case.dem;
    if let Some(dt) = d.dt {
        positive("dem.dt", dt)?;
    }
    in_range(
        "dem.dt_fraction",
        d.dt_fraction,
        1e-6,
        1.0,
        "must be in (0, 1]",
    )?;
    in_range(
        "dem.skin",
        d.skin,
        0.01,
        10.0,
        "must be in [0.01, 10] (fraction of the smallest radius)",
    )?;
    positive("dem.sleep_speed", d.sleep_speed)?;
    positive("dem.sleep_balance", d.sleep_balance)?;
    if d.sleep_steps == 0 {
        return Err(GritError::invalid(
            "dem.sleep_steps",
            d.sleep_steps,
            "must be >= 1",
        ));
    }
    if d.gravity.iter().any(|g| !g.is_finite()) {
        return Err(GritError::invalid(
            "dem.gravity",
            format!("{:?}", d.gravity),
            "must be finite",
        ));
    }

    if let Some(pen) = &case.penetrometer {
        positive("penetrometer.inradius", pen.inradius)?;
        positive("penetrometer.length", pen.length)?;
        positive("penetrometer.tip_length", pen.tip_length)?;
        positive("penetrometer.speed", pen.speed)?;
        if !matches!(case.container, Container::Cylinder { .. }) {
            return Err(GritError::invalid(
                "penetrometer",
                "",
                "needs container.kind = \"cylinder\"",
            ));
        }
    }

    if case.stages.is_empty() {
        return Err(GritError::invalid(
            "stages",
            "[]",
            "give at least one [[stages]] table",
        ));
    }
    let mut cemented = false;
    for (i, s) in case.stages.iter().enumerate() {
        let key = |k: &str| format!("stages[{i}].{k}");
        match s {
            Stage::Generate { fill_height, .. } => {
                positive(&key("fill_height"), *fill_height)?;
                if p.classes.is_empty() {
                    return Err(GritError::invalid(
                        key("kind"),
                        "generate",
                        "needs particles.classes",
                    ));
                }
                if i != 0 {
                    return Err(GritError::invalid(
                        key("kind"),
                        "generate",
                        "must be the first stage",
                    ));
                }
                if let Container::Cylinder { height, .. } = case.container {
                    if *fill_height > height {
                        return Err(GritError::invalid(
                            key("fill_height"),
                            fill_height,
                            format!("must not exceed container.height = {height}"),
                        ));
                    }
                }
            }
            Stage::Settle {
                max_steps,
                rest_speed,
                ..
            } => {
                positive(&key("rest_speed"), *rest_speed)?;
                nonzero(&key("max_steps"), *max_steps)?;
            }
            Stage::Consolidate {
                target_stress,
                tolerance,
                max_wall_speed,
                gain,
                rest_speed,
                max_steps,
                ..
            } => {
                positive(&key("target_stress"), *target_stress)?;
                in_range(
                    &key("tolerance"),
                    *tolerance,
                    1e-6,
                    0.5,
                    "must be in (0, 0.5]",
                )?;
                positive(&key("max_wall_speed"), *max_wall_speed)?;
                positive(&key("gain"), *gain)?;
                positive(&key("rest_speed"), *rest_speed)?;
                nonzero(&key("max_steps"), *max_steps)?;
                if matches!(case.container, Container::None) {
                    return Err(GritError::invalid(
                        key("kind"),
                        "consolidate",
                        "needs a container with a top wall",
                    ));
                }
            }
            Stage::Cement { .. } => {
                if cemented {
                    return Err(GritError::invalid(
                        key("kind"),
                        "cement",
                        "bonds form once (WCM): only one cement stage",
                    ));
                }
                cemented = true;
            }
            Stage::Perforate {
                depth, max_steps, ..
            } => {
                if case.penetrometer.is_none() {
                    return Err(GritError::invalid(
                        key("kind"),
                        "perforate",
                        "needs a [penetrometer] table",
                    ));
                }
                if let Some(dp) = depth {
                    positive(&key("depth"), *dp)?;
                }
                nonzero(&key("max_steps"), *max_steps)?;
            }
            Stage::Run { steps, top_wall } => {
                nonzero(&key("steps"), *steps)?;
                if !top_wall.is_empty() && matches!(case.container, Container::None) {
                    return Err(GritError::invalid(
                        key("top_wall"),
                        "set",
                        "the container has no top wall: give a cylinder or box container",
                    ));
                }
                for (k, p) in top_wall.iter().enumerate() {
                    let key = key(&format!("top_wall[{k}]"));
                    whole_steps(case, &key, p.duration)?;
                    if !p.speed.is_finite() {
                        return Err(GritError::invalid(
                            format!("{key}.speed"),
                            p.speed,
                            "must be finite",
                        ));
                    }
                }
            }
            Stage::Produce(p) => super::fluid::validate_produce(&key, p)?,
        }
    }
    if case.backend.dem_ranks == 0 {
        return Err(GritError::invalid(
            "backend.dem_ranks",
            0,
            "must be at least 1 (the MPI ranks of the LIGGGHTS worker)",
        ));
    }
    if case.backend.dem_ranks > 1 && case.backend.dem == super::DemEngine::Native {
        return Err(GritError::invalid(
            "backend.dem_ranks",
            case.backend.dem_ranks,
            "MPI ranks are for backend.dem = \"liggghts\"; the native kernel uses threads (dem.threads, grit run --threads)",
        ));
    }
    validate_produce_needs(case)?;
    let o = &case.output;
    positive("output.ring_width_r", o.ring_width_r)?;
    if let Some(w) = o.ring_width {
        positive("output.ring_width", w)?;
    }
    let n = case.class_counts().iter().sum::<u64>() + p.list.len() as u64;
    for (k, id) in o.history.particles.iter().enumerate() {
        if *id >= n {
            return Err(GritError::invalid(
                format!("output.history.particles[{k}]"),
                id,
                format!("must be < the particle count {n}"),
            ));
        }
    }
    for (k, [a, b]) in o.history.contacts.iter().enumerate() {
        if *a >= n || *b >= n || a == b {
            return Err(GritError::invalid(
                format!("output.history.contacts[{k}]"),
                format!("[{a}, {b}]"),
                format!("must name two different particles < {n}"),
            ));
        }
    }
    Ok(())
}

/// A piece `key` of a motion schedule lasts a whole number of DEM steps (of `dem.dt`, which
/// must be given).
fn whole_steps(case: &Case, key: &str, duration: f64) -> Result<()> {
    let Some(dt) = case.dem.dt else {
        return Err(GritError::invalid(
            key,
            "set",
            "a motion schedule counts whole DEM steps: give dem.dt",
        ));
    };
    positive(&format!("{key}.duration"), duration)?;
    let n = duration / dt;
    if n.round() < 1.0 || (n - n.round()).abs() > 1e-6 * n {
        return Err(GritError::invalid(
            format!("{key}.duration"),
            duration,
            format!(
                "must be a whole number of DEM steps (dem.dt = {dt:e} s): {} steps is {:e} s",
                n.round().max(1.0),
                n.round().max(1.0) * dt
            ),
        ));
    }
    Ok(())
}

/// A listed particle's motion schedule: whole numbers of DEM steps, finite velocities, no
/// second initial velocity, one time step for the whole run.
fn motion(case: &Case, i: usize, s: &crate::case::ParticleSpec) -> Result<()> {
    if s.motion.is_empty() {
        return Ok(());
    }
    if s.velocity != [0.0; 3] {
        return Err(GritError::invalid(
            format!("particles.list[{i}].velocity"),
            format!("{:?}", s.velocity),
            "a particle with a motion schedule moves with its pieces' velocities: drop velocity (the first piece's is its start velocity)",
        ));
    }
    for (k, p) in s.motion.iter().enumerate() {
        let key = format!("particles.list[{i}].motion[{k}]");
        whole_steps(case, &key, p.duration)?;
        if p.velocity.iter().any(|v| !v.is_finite()) {
            return Err(GritError::invalid(
                format!("{key}.velocity"),
                format!("{:?}", p.velocity),
                "must be finite",
            ));
        }
    }
    if let Some(j) = case.stages.iter().position(
        |st| matches!(st, Stage::Produce(p) if p.dem_dt.is_some_and(|d| Some(d) != case.dem.dt)),
    ) {
        return Err(GritError::invalid(
            format!("stages[{j}].dem_dt"),
            "set",
            format!("particles.list[{i}].motion counts its pieces in steps of dem.dt: a produce stage's own dem_dt would move them; drop one of the two"),
        ));
    }
    Ok(())
}

fn nonzero(key: &str, v: u64) -> Result<()> {
    if v > 0 {
        Ok(())
    } else {
        Err(GritError::invalid(key, v, "must be > 0"))
    }
}

/// A produce stage needs a `[fluid]` table and a cylinder; the fluid table is checked on its own.
fn validate_produce_needs(case: &Case) -> Result<()> {
    let produce: Vec<usize> = case
        .stages
        .iter()
        .enumerate()
        .filter(|(_, s)| matches!(s, Stage::Produce(_)))
        .map(|(i, _)| i)
        .collect();
    for &i in &produce {
        if case.fluid.is_none() {
            return Err(GritError::invalid(
                format!("stages[{i}].kind"),
                "produce",
                "needs a [fluid] table",
            ));
        }
        if !matches!(case.container, Container::Cylinder { .. }) {
            return Err(GritError::invalid(
                format!("stages[{i}].kind"),
                "produce",
                "needs container.kind = \"cylinder\" (the O-grid of the sample)",
            ));
        }
        let outlet = case.fluid.as_ref().and_then(|f| f.outlet_radius);
        if case.backend.dem == super::DemEngine::Liggghts {
            if case.fluid.as_ref().is_some_and(|f| f.drag_per_dem_step) {
                return Err(GritError::invalid(
                    "fluid.drag_per_dem_step",
                    true,
                    "is native-DEM only (liggghts-ext applies the coupling step's force for N steps): set it to false, or use backend.dem = \"native\"",
                ));
            }
            // the outlet is the hole of LIGGGHTS's top-wall mesh: the penetrometer's
            let hole = case
                .penetrometer
                .as_ref()
                .map(|p| p.inradius / (std::f64::consts::PI / 8.0).cos());
            match (hole, outlet) {
                (None, _) => {
                    return Err(GritError::invalid(
                        format!("stages[{i}].kind"),
                        "produce",
                        "on backend.dem = \"liggghts\" needs a [penetrometer]: the outlet is the hole of its size in LIGGGHTS's top-wall mesh (a perforate stage pushes it through, else the produce stage opens it); add one, or use backend.dem = \"native\"",
                    ))
                }
                (Some(h), Some(r)) if (r - h).abs() > 1e-9 * h => {
                    return Err(GritError::invalid(
                        "fluid.outlet_radius",
                        r,
                        format!("on backend.dem = \"liggghts\" the outlet is the top-wall mesh's hole, the penetrometer's circumradius {h:.6e} m: leave fluid.outlet_radius out, or use backend.dem = \"native\""),
                    ))
                }
                _ => {}
            }
        }
        if case.penetrometer.is_none() && outlet.is_none() {
            return Err(GritError::invalid(
                format!("stages[{i}].kind"),
                "produce",
                "needs fluid.outlet_radius or a [penetrometer] (outlet = its circumradius)",
            ));
        }
    }
    if let Some(f) = &case.fluid {
        let outlet = f.outlet_radius;
        if produce.is_empty() {
            return Err(GritError::invalid(
                "fluid",
                "[fluid]",
                "is used by a produce stage only: add a [[stages]] kind = \"produce\" or drop the table",
            ));
        }
        // The DEM step of the coupled stage: its dem_dt, else dem.dt when given.
        let dem_dt = case.stages.iter().find_map(|s| match s {
            Stage::Produce(p) => Some(p.dem_dt.or(case.dem.dt)),
            _ => None,
        });
        super::fluid::validate_fluid(f, dem_dt.flatten())?;
        if f.mesh_follows_wall && case.backend.fluid != super::FluidEngine::Native {
            return Err(GritError::invalid(
                "fluid.mesh_follows_wall",
                true,
                "needs backend.fluid = \"native\" (the OpenFOAM plugin's mesh is fixed)",
            ));
        }
        if let Container::Cylinder { diameter, .. } = case.container {
            let r_out = outlet.unwrap_or_else(|| {
                case.penetrometer
                    .as_ref()
                    .map(|p| p.inradius / (std::f64::consts::PI / 8.0).cos())
                    .unwrap_or(0.0)
            });
            if r_out >= 0.5 * diameter {
                return Err(GritError::invalid(
                    "fluid.outlet_radius",
                    r_out,
                    format!("must be < container.diameter / 2 = {}", 0.5 * diameter),
                ));
            }
        }
    }
    Ok(())
}
