//! Dotted key paths into a case: `material.restitution`, `stages[2].target_stress`,
//! `particles.classes[0].diameter`, `dem.gravity[2]`.
use std::fmt;

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A parsed key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyPath {
    pub segs: Vec<Seg>,
    text: String,
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

fn bare_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

impl KeyPath {
    /// Parse `a.b[3].c`. Keys are TOML bare keys (letters, digits, `_`, `-`); indices are
    /// 0-based. The path must start with a key.
    pub fn parse(text: &str) -> Result<KeyPath, String> {
        let mut segs = Vec::new();
        let mut rest = text;
        let mut expect_key = true;
        if text.is_empty() {
            return Err("empty key path".into());
        }
        while !rest.is_empty() {
            if expect_key {
                let end = rest.find(|c: char| !bare_key_char(c)).unwrap_or(rest.len());
                if end == 0 {
                    return Err(format!(
                        "expected a key (letters, digits, _ or -) at `{rest}` in `{text}`"
                    ));
                }
                segs.push(Seg::Key(rest[..end].to_string()));
                rest = &rest[end..];
                expect_key = false;
            } else if let Some(r) = rest.strip_prefix('.') {
                rest = r;
                expect_key = true;
                if rest.is_empty() {
                    return Err(format!("`{text}` ends with `.`"));
                }
            } else if let Some(r) = rest.strip_prefix('[') {
                let close = r
                    .find(']')
                    .ok_or_else(|| format!("unclosed `[` in `{text}`"))?;
                let index: usize = r[..close].trim().parse().map_err(|_| {
                    format!(
                        "`[{}]` in `{text}` is not an index (a whole number >= 0)",
                        &r[..close]
                    )
                })?;
                segs.push(Seg::Index(index));
                rest = &r[close + 1..];
            } else {
                return Err(format!(
                    "unexpected `{}` in `{text}` (use `a.b`, `a[0].b`)",
                    rest.chars().next().unwrap_or(' ')
                ));
            }
        }
        Ok(KeyPath {
            segs,
            text: text.to_string(),
        })
    }

    /// Set the value at this path in a TOML document. Missing tables along the way are made;
    /// array entries must exist (a sweep changes entries, it does not add stages).
    pub fn set(&self, root: &mut toml::Value, value: toml::Value) -> Result<(), String> {
        let mut cur = root;
        let mut done = String::new();
        for (k, seg) in self.segs.iter().enumerate() {
            let last = k + 1 == self.segs.len();
            let next_is_index = matches!(self.segs.get(k + 1), Some(Seg::Index(_)));
            match seg {
                Seg::Key(key) => {
                    let where_ = if done.is_empty() {
                        "the case".to_string()
                    } else {
                        format!("`{done}`")
                    };
                    let table = cur.as_table_mut().ok_or_else(|| {
                        format!("{where_} is not a table, so `{self}` cannot be set")
                    })?;
                    if last {
                        table.insert(key.clone(), value);
                        return Ok(());
                    }
                    if !table.contains_key(key) {
                        if next_is_index {
                            return Err(format!(
                                "`{}` is not in the base case, so `{self}` has no entry to set",
                                join(&done, key)
                            ));
                        }
                        table.insert(key.clone(), toml::Value::Table(Default::default()));
                    }
                    done = join(&done, key);
                    cur = table.get_mut(key).expect("inserted above");
                }
                Seg::Index(i) => {
                    let arr = cur.as_array_mut().ok_or_else(|| {
                        format!("`{done}` is not a list, so `{self}` cannot be set")
                    })?;
                    let n = arr.len();
                    if *i >= n {
                        return Err(format!(
                            "`{done}` has {n} entries in the base case (indices 0 to {}), so `{self}` does not exist",
                            n as i64 - 1
                        ));
                    }
                    done = format!("{done}[{i}]");
                    if last {
                        arr[*i] = value;
                        return Ok(());
                    }
                    cur = &mut arr[*i];
                }
            }
        }
        Ok(())
    }

    /// The value at this path, if there is one.
    pub fn get<'a>(&self, root: &'a toml::Value) -> Option<&'a toml::Value> {
        let mut cur = root;
        for seg in &self.segs {
            cur = match seg {
                Seg::Key(k) => cur.as_table()?.get(k)?,
                Seg::Index(i) => cur.as_array()?.get(*i)?,
            };
        }
        Some(cur)
    }
}

fn join(done: &str, key: &str) -> String {
    if done.is_empty() {
        key.to_string()
    } else {
        format!("{done}.{key}")
    }
}

#[cfg(test)]
mod test {
    use super::*;

    fn doc() -> toml::Value {
        toml::from_str(
            "[material]\nrestitution = 0.5\n[[stages]]\nkind = \"generate\"\n[[stages]]\nkind = \"run\"\nsteps = 3\n",
        )
        .unwrap()
    }

    #[test]
    fn parses_keys_and_indices() {
        let p = KeyPath::parse("stages[1].steps").unwrap();
        assert_eq!(
            p.segs,
            vec![
                Seg::Key("stages".into()),
                Seg::Index(1),
                Seg::Key("steps".into())
            ]
        );
        for bad in [
            "", ".a", "a.", "a[", "a[x]", "a[-1]", "a b", "[0]", "a..b", "a]",
        ] {
            assert!(KeyPath::parse(bad).is_err(), "{bad} parsed");
        }
    }

    #[test]
    fn sets_existing_new_and_indexed_keys() {
        let mut d = doc();
        KeyPath::parse("material.restitution")
            .unwrap()
            .set(&mut d, toml::Value::Float(0.9))
            .unwrap();
        KeyPath::parse("stages[1].steps")
            .unwrap()
            .set(&mut d, toml::Value::Integer(7))
            .unwrap();
        KeyPath::parse("dem.dt")
            .unwrap()
            .set(&mut d, toml::Value::Float(1e-8))
            .unwrap();
        assert_eq!(d["material"]["restitution"].as_float(), Some(0.9));
        assert_eq!(d["stages"][1]["steps"].as_integer(), Some(7));
        assert_eq!(d["dem"]["dt"].as_float(), Some(1e-8));
        let e = KeyPath::parse("stages[2].steps")
            .unwrap()
            .set(&mut d, toml::Value::Integer(1))
            .unwrap_err();
        assert!(e.contains("has 2 entries"), "{e}");
        let e = KeyPath::parse("material.restitution.x")
            .unwrap()
            .set(&mut d, toml::Value::Integer(1))
            .unwrap_err();
        assert!(e.contains("`material.restitution` is not a table"), "{e}");
        let e = KeyPath::parse("output.list[0]")
            .unwrap()
            .set(&mut d, toml::Value::Integer(1))
            .unwrap_err();
        assert!(e.contains("not in the base case"), "{e}");
    }
}
