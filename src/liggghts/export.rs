//! A standalone LIGGGHTS deck: the input script, liggghts-ext and a launcher that loads it
//! into Debian's stock `liggghts` (LD_PRELOAD), so a LIGGGHTS user can run and change the
//! case without grit (`grit export liggghts CASE DIR`).
use super::dem::EXTERNAL_FIX;
use super::library::extension_path;
use super::translate::{id, num, MeshWalls, Translation};
use crate::case::{Case, Stage};
use crate::dem::walls::Servo;
use crate::error::{GritError, Result};
use std::path::{Path, PathBuf};

/// The deck-level form of cementation (what `grit_wcm_cement` does from the host).
pub const CEMENT_COMMAND: &str = "fix wcm_cement all property/global wcmCemented scalar 1";

/// Writes `dir/in.<name>`, `dir/libgrit_wcm.so` and `dir/run.sh`; returns the launcher path.
/// Host-only commands (the `fix external` of grit's fluid forces) are left out.
pub fn export_deck(dir: &Path, name: &str, commands: &[String]) -> Result<PathBuf> {
    let io = |what: &str, e| GritError::io(format!("When writing {what} in {}", dir.display()), e);
    std::fs::create_dir_all(dir).map_err(|e| io("the folder", e))?;
    let ext_fix = format!("fix {EXTERNAL_FIX} ");
    let mut deck = format!(
        "# {name}: written by grit for Debian's LIGGGHTS 3.8 with liggghts-ext (model grit).\n\
         # Run: ./run.sh   (needs: apt-get install liggghts)\n"
    );
    for c in commands {
        if c.trim_start().starts_with(&ext_fix) {
            deck += &format!("# (grit host forces) {c}\n");
        } else {
            deck += c;
            deck.push('\n');
        }
    }
    let input = format!("in.{name}");
    std::fs::write(dir.join(&input), deck).map_err(|e| io(&input, e))?;
    write_launcher(dir, &input)
}

/// Writes the launcher `dir/run.sh` that runs `input` with Debian's stock `liggghts` and
/// liggghts-ext preloaded (copied next to it).
fn write_launcher(dir: &Path, input: &str) -> Result<PathBuf> {
    let io = |what: &str, e| GritError::io(format!("When writing {what} in {}", dir.display()), e);
    let ext = extension_path();
    std::fs::copy(&ext, dir.join("libgrit_wcm.so")).map_err(|e| io("libgrit_wcm.so", e))?;
    let launcher = dir.join("run.sh");
    let script = format!(
        "#!/bin/sh\n\
         # Runs {input} with Debian's LIGGGHTS and grit's weak cement model (libgrit_wcm.so,\n\
         # registered into libliggghts when it is loaded). Extra arguments go to liggghts.\n\
         # Needs: apt-get install liggghts. In parallel: mpirun -np N ./run.sh\n\
         cd \"$(dirname \"$0\")\" || exit 1\n\
         exec env LD_PRELOAD=\"$PWD/libgrit_wcm.so${{LD_PRELOAD:+:$LD_PRELOAD}}\" liggghts -in {input} \"$@\"\n"
    );
    std::fs::write(&launcher, script).map_err(|e| io("run.sh", e))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&launcher, std::fs::Permissions::from_mode(0o755))
            .map_err(|e| io("run.sh", e))?;
    }
    Ok(launcher)
}

/// `grit export liggghts CASE DIR`: the whole case as a standalone LIGGGHTS deck in `dir`
/// (`in.<name>`, the data file, the STL meshes, libgrit_wcm.so, `run.sh`). The stages run as
/// input-script loops with the same criteria as grit's driver, checked every
/// [`super::stage::CHUNK`] steps; a max-steps guard prints why and stops with an error.
/// Returns the launcher's path.
pub fn export_case(case: &Case, dir: &Path) -> Result<PathBuf> {
    let tr = Translation::new(case, "")?;
    tr.write_files(dir)?;
    let deck = case_deck(case, &tr)?;
    let input = format!("in.{}", case.case.name);
    std::fs::write(dir.join(&input), deck)
        .map_err(|e| GritError::io(format!("When writing {input} in {}", dir.display()), e))?;
    write_launcher(dir, &input)
}

/// The input script of [`export_case`].
pub fn case_deck(case: &Case, tr: &Translation) -> Result<String> {
    if let Some(i) = case
        .particles
        .list
        .iter()
        .position(|p| !p.motion.is_empty())
    {
        // The deck's stages run for as many steps as their criteria take: a schedule in
        // whole-run steps cannot be placed in it.
        return Err(GritError::invalid(
            format!("particles.list[{i}].motion"),
            "set",
            "grit export liggghts writes no motion schedules; run the case inside grit with backend.dem = \"liggghts\"",
        ));
    }
    let chunk = super::stage::CHUNK;
    let mut d = String::new();
    let line = |d: &mut String, s: &str| {
        d.push_str(s);
        d.push('\n');
    };
    line(
        &mut d,
        &format!(
            "# grit case '{}' for Debian's LIGGGHTS 3.8 with liggghts-ext (pair_style gran model grit).\n\
             # Written by `grit export liggghts`. Run: ./run.sh   (apt-get install liggghts)\n\
             # Particles: {} (particles.data: the positions grit's generate stage gives for seed {}).\n\
             # Stages: {}. Criteria are checked every {chunk} steps.",
            case.case.name,
            tr.particles.len(),
            case.case.seed,
            case.stages.iter().map(|s| s.name()).collect::<Vec<_>>().join(" > ")
        ),
    );
    let ext_fix = format!("fix {EXTERNAL_FIX} ");
    for c in &tr.setup {
        if c.starts_with("thermo_style") || c.starts_with("thermo_modify") {
            continue; // set with the monitors below
        }
        if c.starts_with(&ext_fix) {
            line(
                &mut d,
                &format!("# (grit host forces, for the fluid coupling) {c}"),
            );
        } else {
            line(&mut d, c);
        }
    }
    let area = tr.sample.area;
    let has_top = tr.top_z.is_some();
    line(&mut d, "\n# monitors: RMS particle speed, top wall stress");
    line(&mut d, "variable vsq atom vx*vx+vy*vy+vz*vz");
    line(&mut d, "compute vsum all reduce sum v_vsq");
    line(&mut d, "variable rms equal sqrt(c_vsum/atoms)");
    if has_top && area > 0.0 {
        line(&mut d, &format!("variable stress equal v_{}", id::STRESS));
        line(
            &mut d,
            "# the top plate's height, from the grains it rests on (within their overlap)",
        );
        line(&mut d, "compute grain_r all property/atom radius");
        line(&mut d, "variable grain_top atom z+c_grain_r");
        line(&mut d, "compute ztop all reduce max v_grain_top");
        line(&mut d, "variable ztop_now equal c_ztop");
        line(
            &mut d,
            "thermo_style custom step atoms ke v_rms v_stress c_ztop",
        );
    } else {
        line(&mut d, "variable stress equal 0");
        line(&mut d, "thermo_style custom step atoms ke v_rms");
    }
    line(&mut d, "thermo_modify lost error norm no");
    let mut meshes: MeshWalls = tr.meshes.clone();
    let dump = |d: &mut String, name: &str| {
        d.push_str(&format!(
            "dump d_{name} all custom 1 stage_{name}.dump id type radius x y z vx vy vz\nrun 0\nundump d_{name}\n"
        ));
    };
    let guard = |d: &mut String, stage: &str, i: usize, what: &str| {
        d.push_str(&format!(
            "if \"{what}\" then \"print 'stage {stage} (stages[{i}]) reached its max_steps guard before its end criterion: raise stages[{i}].max_steps or relax the criterion'\" \"jump SELF stage_{stage}_reached_its_max_steps_guard\"\n"
        ));
    };
    for (i, stage) in case.stages.iter().enumerate() {
        let name = stage.name();
        line(&mut d, &format!("\n# ---- stage {i}: {name}"));
        match stage {
            Stage::Generate { .. } => {
                line(
                    &mut d,
                    "# the particles of particles.data (generated by grit without overlap)",
                );
            }
            Stage::Settle {
                rest_speed,
                min_steps,
                max_steps,
            } => {
                line(&mut d, "variable n equal 0");
                line(&mut d, "run 0 post no");
                line(&mut d, &format!("label settle_{i}"));
                line(&mut d, &format!("run {chunk} pre no post no"));
                line(&mut d, &format!("variable n equal ${{n}}+{chunk}"));
                line(&mut d, &format!("if \"${{n}} >= {min_steps} && ${{rms}} < {}\" then \"jump SELF settle_{i}_done\"", num(*rest_speed)));
                guard(&mut d, name, i, &format!("${{n}} >= {max_steps}"));
                line(&mut d, &format!("jump SELF settle_{i}"));
                line(&mut d, &format!("label settle_{i}_done"));
                line(&mut d, "print \"settle: ${n} steps, RMS speed ${rms} m/s\"");
            }
            Stage::Consolidate {
                target_stress,
                tolerance,
                max_wall_speed,
                gain,
                approach_fraction,
                rest_speed,
                hold_steps,
                max_steps,
            } => {
                if !has_top {
                    return Err(GritError::invalid(
                        format!("stages[{i}]"),
                        "consolidate",
                        "needs a container with a top wall",
                    ));
                }
                let servo = Servo {
                    target_stress: *target_stress,
                    max_wall_speed: *max_wall_speed,
                    gain: *gain,
                    approach_fraction: *approach_fraction,
                };
                line(&mut d, "# stress servo on the top plate, every step: down at vmax below approach_fraction x target,");
                line(
                    &mut d,
                    "# then v = -clamp(gain (target - stress)/target, vmax)",
                );
                for c in meshes.servo(Some(&servo)) {
                    line(&mut d, &c);
                }
                line(
                    &mut d,
                    &format!(
                        "variable err equal abs(({}-v_stress)/{})",
                        num(*target_stress),
                        num(*target_stress)
                    ),
                );
                line(&mut d, "variable n equal 0");
                line(&mut d, "variable held equal 0");
                line(
                    &mut d,
                    "# set-up: move/mesh reads the redefined servo formula from here on",
                );
                line(&mut d, "run 0 post no");
                line(&mut d, &format!("label consolidate_{i}"));
                line(&mut d, &format!("run {chunk} pre no post no"));
                line(&mut d, &format!("variable n equal ${{n}}+{chunk}"));
                line(
                    &mut d,
                    &format!(
                        "if \"${{err}} < {} && ${{rms}} < {}\" then \"variable held equal ${{held}}+{chunk}\" else \"variable held equal 0\"",
                        num(*tolerance),
                        num(*rest_speed)
                    ),
                );
                line(
                    &mut d,
                    &format!(
                        "if \"${{held}} >= {hold_steps}\" then \"jump SELF consolidate_{i}_done\""
                    ),
                );
                guard(&mut d, name, i, &format!("${{n}} >= {max_steps}"));
                line(&mut d, &format!("jump SELF consolidate_{i}"));
                line(&mut d, &format!("label consolidate_{i}_done"));
                line(&mut d, "print \"consolidate: ${n} steps, stress ${stress} Pa, grains up to ${ztop_now} m\"");
                line(&mut d, "# the plate stays where the servo left it");
                for c in meshes.servo(None) {
                    line(&mut d, &c);
                }
            }
            Stage::Cement { relax_steps } => {
                line(&mut d, "# cementation: every contact becomes a bond (breaks at point C); later contacts are Hertz");
                line(&mut d, CEMENT_COMMAND);
                if *relax_steps > 0 {
                    line(&mut d, &format!("run {relax_steps}"));
                }
            }
            Stage::Perforate {
                depth,
                relax_steps,
                max_steps,
            } => {
                let pen = case
                    .penetrometer
                    .as_ref()
                    .expect("validated: perforate needs a penetrometer");
                let z0 = num(tr.sample.z_bottom + 2.0 * tr.r_max);
                line(
                    &mut d,
                    "# penetrometer from one r_max above the top plate down to the depth and out",
                );
                line(&mut d, "variable zt equal ${ztop_now}");
                line(
                    &mut d,
                    &format!("variable pz0 equal ${{zt}}+{}", num(tr.r_max)),
                );
                match depth {
                    Some(dp) => {
                        line(&mut d, &format!("variable pz1a equal ${{zt}}-{}", num(*dp)));
                        line(
                            &mut d,
                            &format!("variable pz1 equal (v_pz1a>{z0})*v_pz1a+(v_pz1a<={z0})*{z0}"),
                        );
                    }
                    // default: the apex stops one largest diameter above the bottom plate
                    None => line(&mut d, &format!("variable pz1 equal {z0}")),
                }
                line(
                    &mut d,
                    &format!(
                        "variable pen_n equal ceil((v_pz0-v_pz1)/({}*dt))",
                        num(pen.speed)
                    ),
                );
                line(
                    &mut d,
                    &format!("variable pen_total equal 2*v_pen_n+{relax_steps}"),
                );
                guard(&mut d, name, i, &format!("${{pen_total}} > {max_steps}"));
                for c in meshes.penetrometer_insert(-pen.speed) {
                    line(&mut d, &c);
                }
                line(&mut d, "run ${pen_n}");
                dump(&mut d, "full_penetration");
                for c in MeshWalls::penetrometer_speed(pen.speed) {
                    line(&mut d, &c);
                }
                line(&mut d, "run ${pen_n}");
                for c in meshes.penetrometer_remove() {
                    line(&mut d, &c);
                }
                if *relax_steps > 0 {
                    line(&mut d, &format!("run {relax_steps}"));
                }
            }
            Stage::Run { steps, top_wall } if top_wall.is_empty() => {
                line(&mut d, &format!("run {steps}"))
            }
            Stage::Run { .. } => {
                return Err(GritError::invalid(
                    format!("stages[{i}].top_wall"),
                    "set",
                    "grit export liggghts writes no wall schedules; run the case inside grit with backend.dem = \"liggghts\"",
                ))
            }
            Stage::Produce(_) => return Err(GritError::invalid(
                format!("stages[{i}].kind"),
                "produce",
                "grit export liggghts writes the dry stages; the fluid coupling runs inside grit",
            )),
        }
        dump(&mut d, name);
    }
    line(&mut d, "\nprint \"grit deck done\"");
    Ok(d)
}
