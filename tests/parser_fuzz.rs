//! Property tests of the parsers: whatever the input, `Case::from_toml`, `Sweep::from_toml`
//! and `KeyPath::parse`/`set` return Ok or Err and never panic, hang or allocate without
//! bound. Inputs come from a seeded generator (ChaCha8, so a failure reproduces): random
//! bytes, random TOML-like token soup, and every shipped case and sweep file with random
//! edits (lines deleted, duplicated, swapped or cut; numbers replaced by extremes such as 0,
//! -1, 1e308, nan, inf, 2^64; values replaced by other types; keys and kinds renamed).
//! A panicking input is written to target/fuzz-failures/ and named in the failure.
use grit::case::Case;
use grit::sweep::path::KeyPath;
use grit::sweep::Sweep;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every .toml under the given folders of the repository.
fn files(dirs: &[&str]) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for d in dirs {
        let mut stack = vec![root().join(d)];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).unwrap().flatten() {
                let path = e.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.extension().is_some_and(|x| x == "toml") {
                    out.push((path.clone(), std::fs::read_to_string(&path).unwrap()));
                }
            }
        }
    }
    out.sort();
    out
}

const EXTREMES: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "1e400",
    "0x7fffffffffffffff",
    "\"\"",
    "\"x\"",
    "true",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "3",
    "0.5",
    "2e-8",
    "1e9",
];

const TOKENS: &[&str] = &[
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    ",",
    ".",
    "\"",
    "'",
    "\n",
    " ",
    "#",
    "case",
    "material",
    "stages",
    "kind",
    "particles",
    "list",
    "classes",
    "container",
    "dem",
    "dt",
    "name",
    "run",
    "steps",
    "generate",
    "consolidate",
    "cement",
    "perforate",
    "settle",
    "cylinder",
    "box",
    "none",
    "position",
    "radius",
    "diameter",
    "count",
    "1",
    "-1",
    "0.5",
    "1e-8",
    "nan",
    "inf",
    "true",
    "\"\"\"",
    "'''",
    "\\u0000",
    "é",
    "sweep",
    "axes",
    "key",
    "values",
    "range",
    "log_range",
    "from",
    "to",
    "mode",
    "grid",
    "zip",
    "set",
    "plot",
    "x",
    "y",
    "base",
    "slurm",
    "options",
    "cpus_per_task",
    "restitution",
    "target_stress",
    "[0]",
    "[99]",
];

fn random_bytes(rng: &mut ChaCha8Rng) -> String {
    let n = rng.gen_range(0..400);
    let bytes: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

fn token_soup(rng: &mut ChaCha8Rng) -> String {
    let n = rng.gen_range(0..120);
    (0..n).map(|_| *TOKENS.choose(rng).unwrap()).collect()
}

/// Replace the k-th number-like or value-like span in a line by something else.
fn replace_value(rng: &mut ChaCha8Rng, line: &str) -> String {
    match line.find('=') {
        Some(eq) => {
            let v = EXTREMES.choose(rng).unwrap();
            format!("{} {}", &line[..=eq], v)
        }
        None => line.to_string(),
    }
}

fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Half the inputs get a single edit, so that many still pass and reach the validation
    // rules; the rest get up to five.
    let edits = if rng.gen_bool(0.5) {
        1
    } else {
        rng.gen_range(2..6)
    };
    for _ in 0..edits {
        if lines.is_empty() {
            lines.push(token_soup(rng));
            continue;
        }
        let i = rng.gen_range(0..lines.len());
        match rng.gen_range(0..12) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 => {
                let j = rng.gen_range(0..lines.len());
                lines.swap(i, j);
            }
            3..=5 => lines[i] = replace_value(rng, &lines[i]),
            6 => {
                // Cut the line at a random character.
                let cut = rng.gen_range(0..=lines[i].chars().count());
                lines[i] = lines[i].chars().take(cut).collect();
            }
            7 => {
                // Rename a key.
                if let Some(eq) = lines[i].find('=') {
                    let rest = lines[i][eq..].to_string();
                    lines[i] = format!("{}{}", TOKENS.choose(rng).unwrap(), rest);
                }
            }
            8 => {
                // Numbers inside inline arrays and tables: change one digit run.
                let l = &lines[i];
                if let Some(p) = l.find(|c: char| c.is_ascii_digit()) {
                    let end = l[p..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                        .map(|e| p + e)
                        .unwrap_or(l.len());
                    lines[i] = format!("{}{}{}", &l[..p], EXTREMES.choose(rng).unwrap(), &l[end..]);
                }
            }
            9 => {
                let c = *TOKENS.choose(rng).unwrap();
                let at = rng.gen_range(0..=lines[i].len());
                let at = (0..=at)
                    .rev()
                    .find(|k| lines[i].is_char_boundary(*k))
                    .unwrap_or(0);
                lines[i].insert_str(at, c);
            }
            10 => lines.insert(i, token_soup(rng)),
            _ => {
                // A stage of another kind, or a table header changed.
                let kinds = [
                    "generate",
                    "settle",
                    "consolidate",
                    "cement",
                    "perforate",
                    "run",
                    "produce",
                    "",
                ];
                if lines[i].trim_start().starts_with("kind") {
                    lines[i] = format!("kind = \"{}\"", kinds.choose(rng).unwrap());
                } else if lines[i].starts_with('[') {
                    lines[i] = format!("[{}]", TOKENS.choose(rng).unwrap());
                }
            }
        }
    }
    let mut out = lines.join("\n");
    if rng.gen_bool(0.1) {
        // Truncate anywhere (mid-string, mid-table).
        let cut = rng.gen_range(0..=out.len());
        let cut = (0..=cut)
            .rev()
            .find(|k| out.is_char_boundary(*k))
            .unwrap_or(0);
        out.truncate(cut);
    }
    out
}

fn save_failure(kind: &str, k: usize, text: &str) -> PathBuf {
    let dir = root().join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(format!("{kind}-{k}.toml"));
    let _ = std::fs::write(&p, text);
    p
}

fn no_panic<T>(kind: &str, k: usize, text: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            let p = save_failure(kind, k, text);
            panic!(
                "{kind} input {k} panicked ({msg}); the input is in {}",
                p.display()
            );
        }
    }
}

#[test]
fn the_case_parser_never_panics() {
    let seeds = files(&["cases", "tests/cases"]);
    assert!(seeds.len() >= 15, "{} shipped cases", seeds.len());
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (mut ok, mut err, mut setups) = (0, 0, 0);
    let n = 30000;
    for k in 0..n {
        let text = match k % 10 {
            0 => random_bytes(&mut rng),
            1 => token_soup(&mut rng),
            _ => {
                let seed = &seeds[rng.gen_range(0..seeds.len())].1;
                mutate(&mut rng, seed)
            }
        };
        match no_panic("case", k, &text, || Case::from_toml(&text, "fuzz.toml")) {
            Ok(case) => {
                ok += 1;
                // A listed sample (no generation) is cheap to build: the run's setup must
                // take or refuse it without a panic too.
                let listed = !matches!(
                    case.stages.first(),
                    Some(grit::case::Stage::Generate { .. })
                );
                if listed && case.particles.list.len() <= 1000 {
                    let _ = no_panic("setup", k, &text, || {
                        grit::setup::native_from_case(&case).map(|_| ())
                    });
                    setups += 1;
                }
            }
            Err(e) => {
                // An error names its source.
                assert!(e.to_string().starts_with("fuzz.toml: "), "{e}");
                err += 1;
            }
        }
    }
    eprintln!("case parser: {n} inputs, {ok} accepted ({setups} also built), {err} refused");
    // The mutations must exercise both sides: valid edits and refused ones.
    assert!(ok > n / 50 && err > n / 2, "{ok} accepted, {err} refused");
}

#[test]
fn the_sweep_parser_never_panics() {
    let sweeps = files(&["tests/cases/sweep"]);
    let sweeps: Vec<_> = sweeps
        .into_iter()
        .filter(|(p, t)| t.contains("[sweep]") && p.exists())
        .collect();
    assert!(!sweeps.is_empty());
    let bases = files(&["tests/cases/good", "tests/cases/sweep", "cases/mini"]);
    let bases: Vec<_> = bases
        .into_iter()
        .filter(|(_, t)| !t.contains("[sweep]"))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(61);
    let (mut ok, mut err) = (0, 0);
    let n = 10000;
    for k in 0..n {
        let text = match k % 10 {
            0 => random_bytes(&mut rng),
            1 => token_soup(&mut rng),
            _ => {
                let seed = &sweeps[rng.gen_range(0..sweeps.len())].1;
                mutate(&mut rng, seed)
            }
        };
        // Mostly a valid base; sometimes a broken one.
        let base = bases.choose(&mut rng).unwrap().1.clone();
        let base = if rng.gen_bool(0.2) {
            mutate(&mut rng, &base)
        } else {
            base
        };
        let r = no_panic("sweep", k, &format!("{text}\n# base:\n{base}"), || {
            Sweep::from_toml(&text, "fuzz-sweep.toml", &base)
        });
        match r {
            Ok(s) => {
                ok += 1;
                assert!(!s.runs.is_empty() && s.runs.len() <= grit::sweep::spec::MAX_RUNS);
                // Every resolved case is TOML that the case parser takes or refuses, no panic.
                for run in s.runs.iter().take(3) {
                    let _ = no_panic("resolved", k, &run.case_text, || {
                        Case::from_toml(&run.case_text, "run")
                    });
                }
            }
            Err(_) => err += 1,
        }
    }
    eprintln!("sweep parser: {n} inputs, {ok} accepted, {err} refused");
    assert!(ok > n / 50 && err > n / 2, "{ok} accepted, {err} refused");
}

#[test]
fn key_paths_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let doc: toml::Value = toml::from_str(
        &std::fs::read_to_string(root().join("cases/mini/perforation.toml")).unwrap(),
    )
    .unwrap();
    let alphabet: Vec<char> = "abcdemrst_-.[]0123456789 \"é".chars().collect();
    let parts = [
        "material",
        "restitution",
        "stages",
        "[0]",
        "[2]",
        "[999999999999999999999]",
        ".",
        "dem",
        "dt",
        "gravity",
        "[1]",
        "particles",
        "classes",
        "diameter",
        "kind",
        "x",
    ];
    let mut set_ok = 0;
    for k in 0..20000 {
        let path: String = if k % 2 == 0 {
            (0..rng.gen_range(0..20))
                .map(|_| *alphabet.choose(&mut rng).unwrap())
                .collect()
        } else {
            (0..rng.gen_range(1..6))
                .map(|_| *parts.choose(&mut rng).unwrap())
                .collect::<Vec<_>>()
                .join(if rng.gen_bool(0.7) { "." } else { "" })
        };
        let parsed = no_panic("path", k, &path, || KeyPath::parse(&path));
        if let Ok(p) = parsed {
            let mut d = doc.clone();
            let r = no_panic("path-set", k, &path, || {
                p.set(&mut d, toml::Value::Float(0.5))
            });
            if r.is_ok() {
                set_ok += 1;
                assert_eq!(p.get(&d).and_then(|v| v.as_float()), Some(0.5), "{path}");
            }
        }
    }
    assert!(set_ok > 100, "{set_ok}");
}

#[test]
fn a_panic_is_caught_and_its_input_kept() {
    let r = catch_unwind(|| no_panic("selftest", 0, "x = 1", || panic!("boom")));
    let msg = r.unwrap_err();
    let msg = msg.downcast_ref::<String>().unwrap();
    assert!(msg.contains("selftest input 0 panicked (boom)"), "{msg}");
    let kept = root().join("target/fuzz-failures/selftest-0.toml");
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "x = 1");
    let _ = std::fs::remove_file(kept);
}
