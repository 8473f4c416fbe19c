//! OpenFOAM v1912 ASCII dictionaries: comments, `key value;` and `key { }` entries, lists,
//! quoted (regular-expression) keys, `#include` and its variants, `$` variables, read into a
//! [`Dict`] whose accessors turn wrong or missing values into `file:line` messages.
use crate::error::{GritError, Result};
use crate::vec3::Vec3;
use regex::Regex;
use rustc_hash::FxHashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// `{ }` blocks nested deeper than this are refused (rather than overflowing the stack).
const MAX_DICT_DEPTH: usize = 128;
/// `#include`s nested deeper than this are refused (a file including itself).
const MAX_INCLUDE_DEPTH: usize = 32;
/// The longest `$` variable name accepted.
const MAX_VAR_NAME: usize = 1024;
/// The largest list OpenFOAM's 32-bit labels can size.
const MAX_LIST: usize = i32::MAX as usize;
/// Where `#includeEtc` looks when `WM_PROJECT_DIR` is unset (Debian's openfoam package).
const DEFAULT_PROJECT_DIR: &str = "/usr/share/openfoam";

/// A parsed dictionary (a file, or a `{ }` block inside one).
#[derive(Clone, Debug)]
pub struct Dict {
    meta: Arc<Meta>,
    entries: Vec<Entry>,
}

/// Where a dictionary came from, for messages.
#[derive(Debug)]
struct Meta {
    /// The file holding its text.
    file: Arc<Path>,
    /// Its keys from the top of the file, joined by '.' ("" for a file).
    name: String,
    /// Line of its key (0 for a file).
    line: usize,
}

#[derive(Clone, Debug)]
pub struct Entry {
    pub key: String,
    /// The key was quoted ("alpha.water.*"): a regular expression matched against whole keys.
    pub pattern: bool,
    /// 1-based line of the key in `file`.
    pub line: usize,
    pub value: Value,
    /// The file the entry was written in (an `#include`d one for included entries).
    file: Arc<Path>,
    /// `^(?:key)$` for a pattern key.
    regex: Option<Regex>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `key { ... }`
    Dict(Dict),
    /// `key tokens... ;`
    Tokens(Vec<Token>),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Token {
    /// Identifiers, keywords, `List<scalar>`, `uniform`, `hex`, `div(phi,U)`.
    Word(String),
    /// "quoted" (without the quotes); also a `#{ ... #}` verbatim block.
    Str(String),
    /// 1, -9.81, 1e-07, 2.16438.
    Num(f64),
    /// One of ( ) [ ], or { } around the value of a compact list `N{value}`.
    Punct(char),
    /// A `{ }` block inside a token list, e.g. a patch of blockMeshDict's `boundary ( ... )`.
    Dict(Dict),
}

#[derive(Clone, Debug, PartialEq)]
pub enum FieldValue {
    UniformScalar(f64),
    UniformVector(Vec3),
    /// `nonuniform List<scalar> N ( ... )`, or `N{v}`.
    Scalars(Vec<f64>),
    /// `nonuniform List<vector> N ( (x y z) ... )`, or `N{(x y z)}`.
    Vectors(Vec<Vec3>),
}

/// Dictionaries are equal when their entries are (keys and values, wherever written).
impl PartialEq for Dict {
    fn eq(&self, other: &Self) -> bool {
        self.entries == other.entries
    }
}

/// Entries are equal when their keys and values are (the place written is not compared).
impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key && self.pattern == other.pattern && self.value == other.value
    }
}

impl Entry {
    /// The file the entry was written in: `Dict::file` or one it `#include`s.
    pub fn file(&self) -> &Path {
        &self.file
    }
    /// The entry's key is a pattern that matches all of `key`.
    fn matches(&self, key: &str) -> bool {
        self.regex.as_ref().is_some_and(|r| r.is_match(key))
    }
}

impl Dict {
    /// Read and parse a file; the FoamFile header stays as an entry "FoamFile".
    pub fn read(path: &Path) -> Result<Dict> {
        let bytes = std::fs::read(path).map_err(|e| {
            let mut gz = path.as_os_str().to_owned();
            gz.push(".gz");
            let message = if Path::new(&gz).is_file() {
                format!(
                    "only the compressed {} exists: gunzip it (grit reads uncompressed ASCII)",
                    Path::new(&gz).display()
                )
            } else {
                format!("cannot read this file ({e}): check the path")
            };
            GritError::CaseFile {
                path: path.display().to_string(),
                message,
            }
        })?;
        Dict::parse(&String::from_utf8_lossy(&bytes), path)
    }

    /// Parse text; `origin` is the path used in messages and to resolve #include.
    /// `<case>` and `$FOAM_CASE` in include names stand for the directory above `origin`'s.
    pub fn parse(text: &str, origin: &Path) -> Result<Dict> {
        let project = std::env::var_os("WM_PROJECT_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_PROJECT_DIR));
        Dict::parse_with_etc(text, origin, &project.join("etc"))
    }

    /// [`Dict::parse`] with `#includeEtc` resolved under `etc`.
    fn parse_with_etc(text: &str, origin: &Path, etc: &Path) -> Result<Dict> {
        let file: Arc<Path> = Arc::from(origin);
        let case_dir = origin
            .parent()
            .and_then(Path::parent)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let mut parser = Parser {
            frames: vec![Frame::new(file.clone(), String::new(), 0)],
            case_dir,
            etc: etc.to_path_buf(),
            includes: 0,
        };
        let mut lexer = Lexer::new(text, file);
        parser.entries(&mut lexer, None, true)?;
        Ok(parser.pop_dict())
    }

    /// The file the dictionary was written in.
    pub fn file(&self) -> &Path {
        &self.meta.file
    }

    /// The entry for `key`: the last entry with exactly that key, else the pattern entries
    /// tried from the last to the first (full match, as OpenFOAM).
    pub fn get(&self, key: &str) -> Option<&Entry> {
        find(&self.entries, key)
    }

    /// The entries in file order; a repeated key holds the last value (dictionaries merged).
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    pub fn contains(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    pub fn dict(&self, key: &str) -> Result<&Dict> {
        match &self.require(key, "{ ... }")?.value {
            Value::Dict(d) => Ok(d),
            Value::Tokens(t) => Err(self.error(
                key,
                format!(
                    "{key}: expected a dictionary `{key} {{ ... }}`, found '{}'",
                    show(t)
                ),
            )),
        }
    }

    /// `Ok(None)` when absent; an error when present but not a dictionary.
    pub fn opt_dict(&self, key: &str) -> Result<Option<&Dict>> {
        self.opt(key, Self::dict)
    }

    pub fn tokens(&self, key: &str) -> Result<&[Token]> {
        match &self.require(key, "...;")?.value {
            Value::Tokens(t) => Ok(t),
            Value::Dict(_) => Err(self.error(
                key,
                format!("{key}: expected a value `{key} ...;`, found a dictionary {{ ... }}"),
            )),
        }
    }

    /// Exactly one number; a dimensioned form `[0 2 -1 0 0 0 0] 1e-06` or
    /// `nu [0 2 -1 0 0 0 0] 1e-06` gives its number (the dimensions are not checked).
    pub fn scalar(&self, key: &str) -> Result<f64> {
        let t = self.tokens(key)?;
        match strip_dimensions(t) {
            [Token::Num(v)] => Ok(*v),
            _ => Err(self.error(
                key,
                format!("{key}: expected a number, found '{}'", show(t)),
            )),
        }
    }

    pub fn opt_scalar(&self, key: &str) -> Result<Option<f64>> {
        self.opt(key, Self::scalar)
    }

    /// A non-negative integer.
    pub fn label(&self, key: &str) -> Result<usize> {
        let t = self.tokens(key)?;
        match t {
            [Token::Num(v)] if is_count(*v) => Ok(*v as usize),
            _ => Err(self.error(
                key,
                format!(
                    "{key}: expected a non-negative integer, found '{}'",
                    show(t)
                ),
            )),
        }
    }

    pub fn opt_label(&self, key: &str) -> Result<Option<usize>> {
        self.opt(key, Self::label)
    }

    /// One word or quoted string.
    pub fn word(&self, key: &str) -> Result<&str> {
        let t = self.tokens(key)?;
        match t {
            [Token::Word(w)] | [Token::Str(w)] => Ok(w),
            _ => Err(self.error(
                key,
                format!("{key}: expected one word, found '{}'", show(t)),
            )),
        }
    }

    pub fn opt_word(&self, key: &str) -> Result<Option<&str>> {
        self.opt(key, Self::word)
    }

    /// yes/no, on/off, true/false, y/n; none is false.
    pub fn switch(&self, key: &str) -> Result<bool> {
        let t = self.tokens(key)?;
        let w = match t {
            [Token::Word(w)] | [Token::Str(w)] => w.as_str(),
            _ => "",
        };
        match w {
            "yes" | "on" | "true" | "y" => Ok(true),
            "no" | "off" | "false" | "n" | "none" => Ok(false),
            _ => Err(self.error(
                key,
                format!(
                    "{key}: expected a switch (yes/no, on/off, true/false), found '{}'",
                    show(t)
                ),
            )),
        }
    }

    pub fn opt_switch(&self, key: &str) -> Result<Option<bool>> {
        self.opt(key, Self::switch)
    }

    /// `( x y z )`, optionally dimensioned as [`Dict::scalar`].
    pub fn vector(&self, key: &str) -> Result<Vec3> {
        let t = self.tokens(key)?;
        let v = strip_dimensions(t);
        match vector_item(v) {
            Some((v3, _)) if v.len() == 5 => Ok(v3),
            _ => Err(self.error(
                key,
                format!("{key}: expected a vector (x y z), found '{}'", show(t)),
            )),
        }
    }

    /// A field entry such as internalField / value / inletValue / p0: `uniform v`,
    /// `nonuniform List<scalar> N (...)`, `nonuniform List<vector> N ((..) ...)`, either
    /// list also as `N{v}`; a bare number or vector reads as uniform (as OpenFOAM, which
    /// warns).
    pub fn field(&self, key: &str) -> Result<FieldValue> {
        let t = self.tokens(key)?;
        let fail = |what: String| self.error(key, format!("{key}: {what}"));
        let expected = "expected `uniform <number>`, `uniform (x y z)` or \
                        `nonuniform List<scalar|vector> N (...)`";
        match t {
            [Token::Word(u), rest @ ..] if u == "uniform" => {
                uniform(rest).ok_or_else(|| fail(format!("{expected}, found '{}'", show(t))))
            }
            [Token::Word(n), Token::Word(ty), rest @ ..] if n == "nonuniform" => {
                match ty.as_str() {
                    "List<scalar>" => list(rest, "number", scalar_item).map(FieldValue::Scalars),
                    "List<vector>" => {
                        list(rest, "vector (x y z)", vector_item).map(FieldValue::Vectors)
                    }
                    _ => Err(format!(
                        "grit reads List<scalar> and List<vector> fields, found '{ty}'"
                    )),
                }
                .map_err(fail)
            }
            _ => uniform(t).ok_or_else(|| fail(format!("{expected}, found '{}'", show(t)))),
        }
    }

    pub fn opt_field(&self, key: &str) -> Result<Option<FieldValue>> {
        self.opt(key, Self::field)
    }

    /// "file:line" of an entry (or of the dict's file when absent), for messages.
    pub fn locate(&self, key: &str) -> String {
        match self.get(key) {
            Some(e) => format!("{}:{}", e.file.display(), e.line),
            None if self.meta.line > 0 => {
                format!("{}:{}", self.meta.file.display(), self.meta.line)
            }
            None => self.meta.file.display().to_string(),
        }
    }

    /// An error about `key` in this dict: GritError::CaseFile { path: locate(key), message }.
    pub fn error(&self, key: &str, message: impl Into<String>) -> GritError {
        GritError::CaseFile {
            path: self.locate(key),
            message: message.into(),
        }
    }

    /// The entry for `key`, or "keyword 'key' is missing".
    fn require(&self, key: &str, shape: &str) -> Result<&Entry> {
        self.get(key).ok_or_else(|| {
            let scope = if self.meta.name.is_empty() {
                String::new()
            } else {
                format!(" in '{}'", self.meta.name)
            };
            self.error(
                key,
                format!("keyword '{key}' is missing{scope}: add `{key} {shape}`"),
            )
        })
    }

    fn opt<'a, T>(
        &'a self,
        key: &str,
        read: impl FnOnce(&'a Self, &str) -> Result<T>,
    ) -> Result<Option<T>> {
        if self.contains(key) {
            read(self, key).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Add `e` as OpenFOAM does: a repeated key replaces the earlier value in place, or
    /// merges into it when both are dictionaries.
    fn merge_entry(&mut self, e: Entry) {
        match self.entries.iter().position(|x| x.key == e.key) {
            Some(i) => merge_into(&mut self.entries[i], e),
            None => self.entries.push(e),
        }
    }
}

/// The entry `get` returns, over `entries`.
fn find<'a>(entries: &'a [Entry], key: &str) -> Option<&'a Entry> {
    entries
        .iter()
        .rev()
        .find(|e| e.key == key)
        .or_else(|| entries.iter().rev().find(|e| e.matches(key)))
}

fn merge_into(old: &mut Entry, new: Entry) {
    if let (Value::Dict(a), Value::Dict(_)) = (&mut old.value, &new.value) {
        if let Value::Dict(b) = new.value {
            for e in b.entries {
                a.merge_entry(e);
            }
        }
    } else {
        *old = new;
    }
}

/// `t` without a leading `[dims]` or `name [dims]`.
fn strip_dimensions(t: &[Token]) -> &[Token] {
    let start = match t {
        [Token::Punct('['), ..] => 0,
        [Token::Word(_), Token::Punct('['), ..] => 1,
        _ => return t,
    };
    match t[start..].iter().position(|x| *x == Token::Punct(']')) {
        Some(i) => &t[start + i + 1..],
        None => t,
    }
}

/// A non-negative integer that a usize holds exactly.
fn is_count(v: f64) -> bool {
    v >= 0.0 && v.fract() == 0.0 && v <= 9_007_199_254_740_992.0
}

fn uniform(t: &[Token]) -> Option<FieldValue> {
    match t {
        [Token::Num(v)] => Some(FieldValue::UniformScalar(*v)),
        _ => match vector_item(t) {
            Some((v, 5)) if t.len() == 5 => Some(FieldValue::UniformVector(v)),
            _ => None,
        },
    }
}

/// A number at the start of `t`, and the tokens it used.
fn scalar_item(t: &[Token]) -> Option<(f64, usize)> {
    match t {
        [Token::Num(v), ..] => Some((*v, 1)),
        _ => None,
    }
}

/// `( x y z )` at the start of `t`, and the tokens it used.
fn vector_item(t: &[Token]) -> Option<(Vec3, usize)> {
    match t {
        [Token::Punct('('), Token::Num(x), Token::Num(y), Token::Num(z), Token::Punct(')'), ..] => {
            Some(([*x, *y, *z], 5))
        }
        _ => None,
    }
}

/// `N ( items )`, `( items )` or `N{item}`.
fn list<T: Clone>(
    t: &[Token],
    what: &str,
    item: fn(&[Token]) -> Option<(T, usize)>,
) -> std::result::Result<Vec<T>, String> {
    let (size, rest) = match t {
        [Token::Num(n), rest @ ..] if is_count(*n) && *n as usize <= MAX_LIST => {
            (Some(*n as usize), rest)
        }
        [Token::Num(n), ..] => {
            return Err(format!(
                "the list size must be an integer from 0 to {MAX_LIST}, found '{}'",
                Token::Num(*n)
            ))
        }
        _ => (None, t),
    };
    match rest {
        [Token::Punct('{'), inner @ .., Token::Punct('}')] => {
            let Some(n) = size else {
                return Err("a compact list `N{value}` needs its size N".into());
            };
            match item(inner) {
                Some((v, used)) if used == inner.len() => Ok(vec![v; n]),
                _ => Err(format!(
                    "expected one {what} in `{n}{{...}}`, found '{}'",
                    show(inner)
                )),
            }
        }
        [Token::Punct('('), inner @ .., Token::Punct(')')] => {
            let mut out = Vec::with_capacity(size.unwrap_or(0).min(inner.len()));
            let mut i = 0;
            while i < inner.len() {
                let Some((v, used)) = item(&inner[i..]) else {
                    return Err(format!(
                        "value {} of the list is not a {what}: found '{}'",
                        out.len() + 1,
                        show(&inner[i..(i + 5).min(inner.len())])
                    ));
                };
                out.push(v);
                i += used;
            }
            match size {
                Some(n) if n != out.len() => Err(format!(
                    "the list says {n} values but holds {}: correct its size or its values",
                    out.len()
                )),
                _ => Ok(out),
            }
        }
        _ => Err(format!(
            "expected a list `N ( ... )` or `N{{value}}`, found '{}'",
            show(t)
        )),
    }
}

impl fmt::Display for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Token::Word(w) => f.write_str(w),
            Token::Str(s) => write!(f, "\"{s}\""),
            Token::Num(v) if *v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e15) => {
                write!(f, "{v:e}")
            }
            Token::Num(v) => write!(f, "{v}"),
            Token::Punct(c) => write!(f, "{c}"),
            Token::Dict(_) => f.write_str("{ ... }"),
        }
    }
}

/// Tokens as written (shortened), for messages.
fn show(t: &[Token]) -> String {
    const MAX: usize = 60;
    let mut s = String::new();
    let mut glue = true;
    for tok in t {
        let closing = matches!(tok, Token::Punct(')' | ']' | '}'));
        if !glue && !closing {
            s.push(' ');
        }
        s.push_str(&tok.to_string());
        glue = matches!(tok, Token::Punct('(' | '[' | '{'));
        if s.chars().count() > MAX {
            return s.chars().take(MAX).collect::<String>() + " ...";
        }
    }
    s
}

fn case_error(file: &Path, line: usize, message: impl Into<String>) -> GritError {
    GritError::CaseFile {
        path: format!("{}:{line}", file.display()),
        message: message.into(),
    }
}

/// A lexical token and its 1-based line.
#[derive(Debug)]
enum Lex {
    Word(String),
    Str(String),
    Num(f64),
    /// `(` or `[`
    Open(char),
    /// `)` or `]`
    Close(char),
    LBrace,
    RBrace,
    Semi,
    /// `$name` (the name without `$`; `${name}` gives name)
    Var(String),
    /// `#name`
    Directive(String),
    Eof,
}

impl fmt::Display for Lex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Lex::Word(w) => f.write_str(w),
            Lex::Str(s) => write!(f, "\"{s}\""),
            Lex::Num(v) => write!(f, "{}", Token::Num(*v)),
            Lex::Open(c) | Lex::Close(c) => write!(f, "{c}"),
            Lex::LBrace => f.write_str("{"),
            Lex::RBrace => f.write_str("}"),
            Lex::Semi => f.write_str(";"),
            Lex::Var(v) => write!(f, "${v}"),
            Lex::Directive(d) => write!(f, "#{d}"),
            Lex::Eof => f.write_str("the end of the file"),
        }
    }
}

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
    file: Arc<Path>,
    peeked: Option<(Lex, usize)>,
}

/// Bytes that end a word or number: whitespace and `;{}()[]"` (a `(` inside a word nests).
fn ends_token(b: u8) -> bool {
    b.is_ascii_whitespace() || matches!(b, b';' | b'{' | b'}' | b'(' | b')' | b'[' | b']' | b'"')
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str, file: Arc<Path>) -> Self {
        Lexer {
            text,
            pos: 0,
            line: 1,
            file,
            peeked: None,
        }
    }

    fn err(&self, line: usize, message: impl Into<String>) -> GritError {
        case_error(&self.file, line, message)
    }

    fn byte(&self, i: usize) -> Option<u8> {
        self.text.as_bytes().get(i).copied()
    }

    /// `text[a..b]`; the lexer cuts only at ASCII bytes, so this is always a char boundary.
    fn slice(&self, a: usize, b: usize) -> &'a str {
        self.text.get(a..b).unwrap_or("")
    }

    fn comment_at(&self, i: usize) -> bool {
        self.byte(i) == Some(b'/') && matches!(self.byte(i + 1), Some(b'/' | b'*'))
    }

    fn peek(&mut self) -> Result<&Lex> {
        if self.peeked.is_none() {
            self.peeked = Some(self.scan()?);
        }
        Ok(self.peeked.as_ref().map(|(l, _)| l).unwrap_or(&Lex::Eof))
    }

    fn next(&mut self) -> Result<(Lex, usize)> {
        match self.peeked.take() {
            Some(p) => Ok(p),
            None => self.scan(),
        }
    }

    /// Whitespace and comments.
    fn skip_blank(&mut self) -> Result<()> {
        while let Some(b) = self.byte(self.pos) {
            if b == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if b.is_ascii_whitespace() {
                self.pos += 1;
            } else if self.comment_at(self.pos) && self.byte(self.pos + 1) == Some(b'/') {
                while self.byte(self.pos).is_some_and(|b| b != b'\n') {
                    self.pos += 1;
                }
            } else if self.comment_at(self.pos) {
                let open = self.line;
                self.pos += 2;
                loop {
                    match self.byte(self.pos) {
                        None => {
                            return Err(self.err(
                                open,
                                "comment '/*' is not closed by the end of the file: add '*/'",
                            ))
                        }
                        Some(b'*') if self.byte(self.pos + 1) == Some(b'/') => {
                            self.pos += 2;
                            break;
                        }
                        Some(b) => {
                            self.line += usize::from(b == b'\n');
                            self.pos += 1;
                        }
                    }
                }
            } else {
                break;
            }
        }
        Ok(())
    }

    fn scan(&mut self) -> Result<(Lex, usize)> {
        self.skip_blank()?;
        let line = self.line;
        let Some(b) = self.byte(self.pos) else {
            return Ok((Lex::Eof, line));
        };
        let single = match b {
            b';' => Some(Lex::Semi),
            b'{' => Some(Lex::LBrace),
            b'}' => Some(Lex::RBrace),
            b'(' | b'[' => Some(Lex::Open(b as char)),
            b')' | b']' => Some(Lex::Close(b as char)),
            _ => None,
        };
        if let Some(l) = single {
            self.pos += 1;
            return Ok((l, line));
        }
        let lex = match b {
            b'"' => self.string()?,
            b'$' => self.variable()?,
            b'#' => self.directive()?,
            b'0'..=b'9' | b'-' | b'+' | b'.' => {
                let start = self.pos;
                while self
                    .byte(self.pos)
                    .is_some_and(|b| !ends_token(b) && !self.comment_at(self.pos))
                {
                    self.pos += 1;
                }
                let s = self.slice(start, self.pos);
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Lex::Num(v),
                    _ => Lex::Word(s.to_string()),
                }
            }
            _ => {
                let start = self.pos;
                let mut depth = 0usize;
                while let Some(b) = self.byte(self.pos) {
                    if b == b'(' {
                        depth += 1;
                    } else if b == b')' && depth > 0 {
                        depth -= 1;
                    } else if ends_token(b) || self.comment_at(self.pos) {
                        break;
                    }
                    self.pos += 1;
                }
                Lex::Word(self.slice(start, self.pos).to_string())
            }
        };
        Ok((lex, line))
    }

    /// `"..."`: `\"` is a quote, a `\` before a newline joins lines, other `\` stay.
    fn string(&mut self) -> Result<Lex> {
        let open = self.line;
        self.pos += 1;
        let mut out: Vec<u8> = Vec::new();
        let mut escaped = false;
        loop {
            let Some(b) = self.byte(self.pos) else {
                return Err(self.err(
                    open,
                    "string is not closed by the end of the file: add the closing '\"'",
                ));
            };
            self.pos += 1;
            match b {
                b'"' | b'\n' if escaped => {
                    out.pop();
                    if b == b'\n' {
                        self.line += 1;
                    } else {
                        out.push(b);
                    }
                    escaped = false;
                }
                b'"' => break,
                b'\n' => {
                    return Err(self.err(
                        open,
                        "string is not closed on its line: add the closing '\"' \
                         (or end the line with '\\' to continue it)",
                    ))
                }
                _ => {
                    escaped = b == b'\\' && !escaped;
                    out.push(b);
                }
            }
        }
        Ok(Lex::Str(String::from_utf8_lossy(&out).into_owned()))
    }

    /// `$name` or `${name}`.
    fn variable(&mut self) -> Result<Lex> {
        let line = self.line;
        self.pos += 1;
        let name = if self.byte(self.pos) == Some(b'{') {
            let start = self.pos + 1;
            let end = self
                .text
                .get(start..)
                .and_then(|s| s.find(['}', '\n']))
                .map(|i| start + i)
                .filter(|&i| self.byte(i) == Some(b'}'));
            let Some(end) = end else {
                return Err(self.err(line, "'${' is not closed by '}' on its line: add the '}'"));
            };
            self.pos = end + 1;
            self.slice(start, end)
        } else {
            let start = self.pos;
            while self
                .byte(self.pos)
                .is_some_and(|b| !ends_token(b) && !self.comment_at(self.pos))
            {
                self.pos += 1;
            }
            self.slice(start, self.pos)
        };
        if name.is_empty() {
            return Err(self.err(line, "'$' without a variable name: write $name"));
        }
        if name.len() > MAX_VAR_NAME {
            return Err(self.err(line, "variable name longer than 1024 characters"));
        }
        Ok(Lex::Var(name.to_string()))
    }

    /// `#name`, or a `#{ ... #}` verbatim block (a string).
    fn directive(&mut self) -> Result<Lex> {
        let line = self.line;
        self.pos += 1;
        if self.byte(self.pos) == Some(b'{') {
            let start = self.pos + 1;
            let Some(len) = self.text.get(start..).and_then(|s| s.find("#}")) else {
                return Err(self.err(
                    line,
                    "verbatim block '#{' is not closed by the end of the file: add '#}'",
                ));
            };
            let body = self.slice(start, start + len);
            self.line += body.bytes().filter(|&b| b == b'\n').count();
            self.pos = start + len + 2;
            return Ok(Lex::Str(body.to_string()));
        }
        let start = self.pos;
        while self
            .byte(self.pos)
            .is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_')
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.err(
                line,
                "'#' without a directive name: write e.g. #include \"file\"",
            ));
        }
        Ok(Lex::Directive(self.slice(start, self.pos).to_string()))
    }
}

/// A dictionary being read.
struct Frame {
    meta: Meta,
    entries: Vec<Entry>,
    /// Position of each key in `entries`.
    index: FxHashMap<String, usize>,
}

impl Frame {
    fn new(file: Arc<Path>, name: String, line: usize) -> Self {
        Frame {
            meta: Meta { file, name, line },
            entries: Vec::new(),
            index: FxHashMap::default(),
        }
    }
}

/// Where a variable is looked up: a dictionary being read, or a finished one inside it.
#[derive(Clone, Copy)]
enum Place<'a> {
    Frame(usize),
    Dict(&'a Dict),
}

struct Parser {
    /// The file's dictionary, then each enclosing `{ }` being read, innermost last.
    frames: Vec<Frame>,
    /// `<case>` and `$FOAM_CASE`: the directory above the file's own.
    case_dir: PathBuf,
    /// `#includeEtc` resolves under this.
    etc: PathBuf,
    /// `#include`s being read.
    includes: usize,
}

impl Parser {
    fn frame(&mut self) -> &mut Frame {
        let last = self.frames.len() - 1;
        &mut self.frames[last]
    }

    fn pop_dict(&mut self) -> Dict {
        let f = self.frames.pop().expect("a frame per open dictionary");
        Dict {
            meta: Arc::new(f.meta),
            entries: f.entries,
        }
    }

    /// `name` for a block under `key` of the current dictionary.
    fn scoped(&self, key: &str) -> String {
        match self.frames.last() {
            Some(f) if !f.meta.name.is_empty() => format!("{}.{key}", f.meta.name),
            _ => key.to_string(),
        }
    }

    fn insert(&mut self, e: Entry) {
        let f = self.frame();
        match f.index.get(&e.key) {
            Some(&i) => merge_into(&mut f.entries[i], e),
            None => {
                f.index.insert(e.key.clone(), f.entries.len());
                f.entries.push(e);
            }
        }
    }

    /// Entries up to the `}` of the block opened at line `close` (or the end of the file).
    /// `top`: the top level of a file, where a `FoamFile` header is checked.
    fn entries(&mut self, lx: &mut Lexer, close: Option<usize>, top: bool) -> Result<()> {
        loop {
            let (tok, line) = lx.next()?;
            match tok {
                Lex::Eof => {
                    return match close {
                        Some(open) => Err(lx.err(
                            open,
                            format!(
                                "'{{' of '{}' is not closed by the end of the file: add the \
                                 missing '}}'",
                                self.frames.last().map_or("", |f| f.meta.name.as_str())
                            ),
                        )),
                        None => Ok(()),
                    }
                }
                Lex::RBrace if close.is_some() => return Ok(()),
                Lex::RBrace => {
                    return Err(lx.err(
                        line,
                        "'}' closes no block: remove it or add the '{' that opens its block",
                    ))
                }
                Lex::Semi => {}
                Lex::Directive(name) => self.directive(lx, &name, line)?,
                Lex::Var(name) => {
                    self.splice(lx, &name, line)?;
                    if matches!(lx.peek()?, Lex::Semi) {
                        lx.next()?;
                    }
                }
                Lex::Word(key) => self.entry(lx, key, false, line, top)?,
                Lex::Str(key) => self.entry(lx, key, true, line, top)?,
                other => {
                    return Err(lx.err(
                        line,
                        format!(
                            "expected a keyword, found '{other}': an entry is `keyword value;` \
                             or `keyword {{ ... }}`"
                        ),
                    ))
                }
            }
        }
    }

    fn entry(
        &mut self,
        lx: &mut Lexer,
        key: String,
        pattern: bool,
        line: usize,
        top: bool,
    ) -> Result<()> {
        let regex = if pattern {
            let anchored = Regex::new(&key).and_then(|_| Regex::new(&format!("^(?:{key})$")));
            Some(anchored.map_err(|e| {
                let why = e.to_string();
                let why = why.lines().last().unwrap_or("").trim().to_string();
                lx.err(
                    line,
                    format!(
                        "key \"{key}\" is not a valid regular expression ({why}): correct it, \
                         or write the key without quotes"
                    ),
                )
            })?)
        } else {
            None
        };
        let value = if matches!(lx.peek()?, Lex::LBrace) {
            let (_, open) = lx.next()?;
            let name = self.scoped(&key);
            Value::Dict(self.sub_dict(lx, name, line, open)?)
        } else {
            self.value(lx, &key, line)?
        };
        let e = Entry {
            key,
            pattern,
            line,
            value,
            file: lx.file.clone(),
            regex,
        };
        if top && !pattern && e.key == "FoamFile" {
            if let Value::Dict(h) = &e.value {
                if h.opt_word("format").ok().flatten() == Some("binary") {
                    return Err(h.error(
                        "format",
                        "binary format is not supported by grit: set `writeFormat ascii;` \
                         in controlDict and run foamFormatConvert",
                    ));
                }
            }
            if self.includes > 0 {
                return Ok(()); // an included file's header is not an entry of the includer
            }
        }
        self.insert(e);
        Ok(())
    }

    /// The entries of a `{ }` block whose `{` (line `open`) was just read.
    fn sub_dict(&mut self, lx: &mut Lexer, name: String, line: usize, open: usize) -> Result<Dict> {
        if self.frames.len() >= MAX_DICT_DEPTH {
            return Err(lx.err(
                open,
                format!("blocks nested deeper than {MAX_DICT_DEPTH}: close the '{{'s"),
            ));
        }
        self.frames.push(Frame::new(lx.file.clone(), name, line));
        self.entries(lx, Some(open), false)?;
        Ok(self.pop_dict())
    }

    /// The tokens of `key` up to its `;`.
    fn value(&mut self, lx: &mut Lexer, key: &str, line: usize) -> Result<Value> {
        let mut toks: Vec<Token> = Vec::new();
        let mut open: Vec<(char, usize)> = Vec::new();
        let closer = |c: char| match c {
            '(' => ')',
            '[' => ']',
            _ => '}',
        };
        loop {
            let (tok, at) = lx.next()?;
            match tok {
                Lex::Semi | Lex::Eof | Lex::RBrace if !open.is_empty() => {
                    let (c, l) = open[open.len() - 1];
                    let before = match tok {
                        Lex::Semi => format!("before the ';' at line {at}"),
                        Lex::RBrace if c == '{' => {
                            open.pop();
                            toks.push(Token::Punct('}'));
                            continue;
                        }
                        Lex::RBrace => format!("before the '}}' at line {at}"),
                        _ => "by the end of the file".to_string(),
                    };
                    return Err(lx.err(
                        l,
                        format!(
                            "'{c}' in the value of '{key}' is not closed {before}: add the \
                             missing '{}'",
                            closer(c)
                        ),
                    ));
                }
                Lex::Semi => return Ok(Value::Tokens(toks)),
                Lex::Eof => {
                    return Err(lx.err(
                        line,
                        format!(
                            "the value of '{key}' is not ended by ';' before the end of the \
                             file: add ';'"
                        ),
                    ))
                }
                Lex::RBrace => {
                    return Err(lx.err(
                        line,
                        format!(
                            "missing ';' after the value of '{key}' (before the '}}' at line \
                             {at}): end the entry with ';'"
                        ),
                    ))
                }
                Lex::LBrace => {
                    if matches!(toks.last(), Some(Token::Num(n)) if is_count(*n)) {
                        open.push(('{', at)); // a compact list N{value}
                        toks.push(Token::Punct('{'));
                    } else {
                        let name = match toks.last() {
                            Some(Token::Word(w)) => self.scoped(&format!("{key}.{w}")),
                            _ => self.scoped(key),
                        };
                        toks.push(Token::Dict(self.sub_dict(lx, name, at, at)?));
                    }
                }
                Lex::Open(c) => {
                    open.push((c, at));
                    toks.push(Token::Punct(c));
                }
                Lex::Close(c) => match open.pop() {
                    Some((o, _)) if closer(o) == c => toks.push(Token::Punct(c)),
                    Some((o, l)) => {
                        return Err(lx.err(
                            at,
                            format!(
                                "'{c}' in the value of '{key}' does not match the '{o}' opened \
                                 at line {l}: close it with '{}'",
                                closer(o)
                            ),
                        ))
                    }
                    None => {
                        return Err(lx.err(
                            at,
                            format!(
                                "'{c}' in the value of '{key}' closes no list: remove it or add \
                                 its '{}'",
                                if c == ')' { '(' } else { '[' }
                            ),
                        ))
                    }
                },
                Lex::Word(w) => toks.push(Token::Word(w)),
                Lex::Str(s) => toks.push(Token::Str(s)),
                Lex::Num(v) => toks.push(Token::Num(v)),
                Lex::Var(name) => {
                    let v = self
                        .resolve(&name)
                        .map_err(|m| lx.err(at, m))?
                        .value
                        .clone();
                    match v {
                        Value::Tokens(t) => toks.extend(t),
                        Value::Dict(d) if toks.is_empty() && matches!(lx.peek()?, Lex::Semi) => {
                            lx.next()?;
                            let meta = Meta {
                                file: lx.file.clone(),
                                name: self.scoped(key),
                                line,
                            };
                            return Ok(Value::Dict(Dict {
                                meta: Arc::new(meta),
                                entries: d.entries,
                            }));
                        }
                        Value::Dict(d) => toks.push(Token::Dict(d)),
                    }
                }
                Lex::Directive(d) => {
                    let why = if d.starts_with("include") || d == "sinclude" {
                        "inside a value is not supported by grit: put it between entries"
                    } else {
                        "is not supported by grit: replace it by its value"
                    };
                    return Err(lx.err(at, format!("'#{d}' {why}")));
                }
            }
        }
    }

    /// A bare `$name` entry: the entries of dictionary `name`, copied here.
    fn splice(&mut self, lx: &mut Lexer, name: &str, line: usize) -> Result<()> {
        let v = self
            .resolve(name)
            .map_err(|m| lx.err(line, m))?
            .value
            .clone();
        match v {
            Value::Dict(d) => {
                for e in d.entries {
                    self.insert(e);
                }
                Ok(())
            }
            Value::Tokens(_) => Err(lx.err(
                line,
                format!(
                    "'${name}' in place of an entry must name a dictionary, but '{name}' is a \
                     value: write `key ${name};` to copy a value"
                ),
            )),
        }
    }

    fn directive(&mut self, lx: &mut Lexer, name: &str, line: usize) -> Result<()> {
        match name {
            "include" | "sinclude" | "includeIfPresent" | "includeEtc" => {
                let file = match lx.next()? {
                    (Lex::Str(s) | Lex::Word(s), _) => s,
                    (other, _) => {
                        return Err(lx.err(
                            line,
                            format!(
                                "'#{name}' needs a file name, e.g. #{name} \"file\"; found \
                                 '{other}'"
                            ),
                        ))
                    }
                };
                let path = if name == "includeEtc" {
                    self.etc.join(&file)
                } else {
                    let expanded = self.expand(&file).map_err(|m| lx.err(line, m))?;
                    lx.file.parent().unwrap_or(Path::new("")).join(expanded)
                };
                let optional = matches!(name, "sinclude" | "includeIfPresent");
                self.include(lx, &path, optional, &format!("#{name} \"{file}\""), line)
            }
            "inputMode" => {
                lx.next()?; // merge, overwrite, ...: grit always merges
                if matches!(lx.peek()?, Lex::Semi) {
                    lx.next()?;
                }
                Ok(())
            }
            "remove" => self.remove(lx, line),
            _ => Err(lx.err(
                line,
                format!("'#{name}' is not supported by grit: replace it by its value"),
            )),
        }
    }

    fn include(
        &mut self,
        lx: &Lexer,
        path: &Path,
        optional: bool,
        what: &str,
        line: usize,
    ) -> Result<()> {
        if self.includes >= MAX_INCLUDE_DEPTH {
            return Err(lx.err(
                line,
                format!(
                    "{what}: includes nested deeper than {MAX_INCLUDE_DEPTH}: does a file \
                     include itself?"
                ),
            ));
        }
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if optional && e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => {
                return Err(lx.err(
                    line,
                    format!(
                        "{what}: cannot read {} ({e}): create the file or correct its name",
                        path.display()
                    ),
                ))
            }
        };
        let text = String::from_utf8_lossy(&bytes);
        let mut sub = Lexer::new(&text, Arc::from(path));
        self.includes += 1;
        let done = self.entries(&mut sub, None, true);
        self.includes -= 1;
        done
    }

    /// `#remove key`, `#remove "regex"` or `#remove (k1 "k2.*")`.
    fn remove(&mut self, lx: &mut Lexer, line: usize) -> Result<()> {
        let usage = "'#remove' needs a keyword or a list of keywords, e.g. #remove (a \"b.*\")";
        let mut keys = Vec::new();
        match lx.next()? {
            (Lex::Word(w), _) => keys.push((w, false)),
            (Lex::Str(s), _) => keys.push((s, true)),
            (Lex::Open('('), _) => loop {
                match lx.next()? {
                    (Lex::Word(w), _) => keys.push((w, false)),
                    (Lex::Str(s), _) => keys.push((s, true)),
                    (Lex::Close(')'), _) => break,
                    _ => return Err(lx.err(line, usage)),
                }
            },
            _ => return Err(lx.err(line, usage)),
        }
        let mut regexes = Vec::new();
        for (k, pattern) in keys {
            let anchored = if pattern {
                Regex::new(&k).and_then(|_| Regex::new(&format!("^(?:{k})$")))
            } else {
                Regex::new(&format!("^{}$", regex::escape(&k)))
            };
            regexes.push(anchored.map_err(|_| {
                lx.err(
                    line,
                    format!("#remove \"{k}\" is not a valid regular expression"),
                )
            })?);
        }
        let f = self.frame();
        f.entries
            .retain(|e| !regexes.iter().any(|r| r.is_match(&e.key)));
        f.index = f
            .entries
            .iter()
            .enumerate()
            .map(|(i, e)| (e.key.clone(), i))
            .collect();
        Ok(())
    }

    /// An include file name with `<case>`, `<system>`, `<constant>`, `~`, `$FOAM_CASE` and
    /// other `$VAR` / `${VAR}` (environment) expanded.
    fn expand(&self, name: &str) -> std::result::Result<PathBuf, String> {
        let case = self.case_dir.display().to_string();
        let mut s = name.to_string();
        for (tag, sub) in [
            ("<case>", ""),
            ("<system>", "/system"),
            ("<constant>", "/constant"),
        ] {
            if let Some(rest) = name.strip_prefix(tag) {
                s = format!("{case}{sub}{rest}");
            }
        }
        if let Some(rest) = s.strip_prefix('~') {
            let home = std::env::var("HOME").map_err(|_| "HOME is not set".to_string())?;
            s = format!("{home}{rest}");
        }
        let mut out = String::new();
        let mut rest = s.as_str();
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let (var, tail) = match after.strip_prefix('{') {
                Some(b) => match b.find('}') {
                    Some(j) => (&b[..j], &b[j + 1..]),
                    None => return Err(format!("'${{' in the file name '{name}' is not closed")),
                },
                None => {
                    let j = after
                        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .unwrap_or(after.len());
                    (&after[..j], &after[j..])
                }
            };
            let value = if var == "FOAM_CASE" {
                case.clone()
            } else {
                std::env::var(var).map_err(|_| {
                    format!(
                        "environment variable '${var}' in the file name '{name}' is not set: \
                         set it or write the path out"
                    )
                })?
            };
            out.push_str(&value);
            rest = tail;
        }
        out.push_str(rest);
        Ok(PathBuf::from(out))
    }

    /// The entry `$name` names: `name` in the current dictionary, then the enclosing ones;
    /// `a.b` descends into `a`; `:a.b` and `/a/b` start at the top of the file; each
    /// further leading '.' and each `../` goes up one level.
    fn resolve(&self, name: &str) -> std::result::Result<&Entry, String> {
        let last = self.frames.len() - 1;
        let above = || format!("'${name}' goes above the top of the file");
        let found = if name.contains('/') {
            let (mut place, path, mut outward) = match name.strip_prefix('/') {
                Some(p) => (Place::Frame(0), p, false),
                None => (Place::Frame(last), name, true),
            };
            let segs: Vec<&str> = path.split('/').filter(|s| !s.is_empty()).collect();
            let mut found = None;
            for (i, seg) in segs.iter().enumerate() {
                match *seg {
                    "." => outward = false,
                    ".." => {
                        outward = false;
                        place = match place {
                            Place::Frame(j) if j > 0 => Place::Frame(j - 1),
                            _ => return Err(above()),
                        };
                    }
                    key => {
                        let e = self.lookup(place, key, outward);
                        outward = false;
                        match e {
                            Some(e) if i + 1 == segs.len() => found = Some(e),
                            Some(Entry {
                                value: Value::Dict(d),
                                ..
                            }) => place = Place::Dict(d),
                            _ => break,
                        }
                    }
                }
            }
            found
        } else if let Some(rest) = name.strip_prefix(':') {
            self.dotted(Place::Frame(0), rest, false)
        } else if name.starts_with('.') {
            let dots = name.len() - name.trim_start_matches('.').len();
            let up = dots - 1;
            if up > last {
                return Err(above());
            }
            self.dotted(Place::Frame(last - up), &name[dots..], false)
        } else {
            self.dotted(Place::Frame(last), name, true)
        };
        found.ok_or_else(|| {
            format!(
                "variable '${name}' is not defined: no entry '{name}' above this line in this \
                 dictionary or an enclosing one; define it first or correct the name"
            )
        })
    }

    /// `a.b.c` from `place`: a dictionary `a` holding `b.c`, else `a.b` holding `c`, ...,
    /// else the key `a.b.c` itself.
    fn dotted<'a>(&'a self, place: Place<'a>, name: &str, outward: bool) -> Option<&'a Entry> {
        let mut from = 0;
        while let Some(i) = name[from..].find('.') {
            let dot = from + i;
            if let Some(Entry {
                value: Value::Dict(d),
                ..
            }) = self.lookup(place, &name[..dot], outward)
            {
                if let Some(e) = self.dotted(Place::Dict(d), &name[dot + 1..], false) {
                    return Some(e);
                }
            }
            from = dot + 1;
        }
        self.lookup(place, name, outward)
    }

    /// `key` in `place`, then (`outward`) in each enclosing dictionary being read.
    fn lookup<'a>(&'a self, place: Place<'a>, key: &str, outward: bool) -> Option<&'a Entry> {
        if key.is_empty() {
            return None;
        }
        match place {
            Place::Dict(d) => d.get(key),
            Place::Frame(i) if outward => (0..=i)
                .rev()
                .find_map(|j| find(&self.frames[j].entries, key)),
            Place::Frame(i) => find(&self.frames[i].entries, key),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    // The stock damBreak tutorial (OpenFOAM v1912, Debian's openfoam-examples:
    // examples/multiphase/interFoam/laminar/damBreak/damBreak/), verbatim.
    /// system/controlDict
    const CONTROL_DICT: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
    object      controlDict;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

application     interFoam;

startFrom       startTime;

startTime       0;

stopAt          endTime;

endTime         1;

deltaT          0.001;

writeControl    adjustable;

writeInterval   0.05;

purgeWrite      0;

writeFormat     ascii;

writePrecision  6;

writeCompression off;

timeFormat      general;

timePrecision   6;

runTimeModifiable yes;

adjustTimeStep  yes;

maxCo           1;
maxAlphaCo      1;

maxDeltaT       1;

#sinclude   "sampling"

// ************************************************************************* //
"#;
    /// system/sampling
    const SAMPLING: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      sampling;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

functions
{
    sampleSets
    {
        type    sets;
        libs    (sampling);

        writeControl  timeStep;
        writeInterval 1;

        setFormat           vtk;
        interpolationScheme cellPointFace;
        fields ( alpha.water );

        sets
        (
            gauge_1
            {
                type    face;
                axis    y;
                start   (0.02 0.20 0.005);
                end     (0.02 0.25 0.005);
                nPoints 100;
            }

            gauge_2
            {
                type    face;
                axis    y;
                start   (0.2 0.03 0.005);
                end     (0.2 0.55 0.005);
                nPoints 100;
            }
        );
    }
}

// ************************************************************************* //
"#;
    /// system/fvSolution
    const FV_SOLUTION: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
    object      fvSolution;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

solvers
{
    "alpha.water.*"
    {
        nAlphaCorr      2;
        nAlphaSubCycles 1;
        cAlpha          1;

        MULESCorr       yes;
        nLimiterIter    5;

        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0;
    }

    "pcorr.*"
    {
        solver          PCG;
        preconditioner  DIC;
        tolerance       1e-5;
        relTol          0;
    }

    p_rgh
    {
        solver          PCG;
        preconditioner  DIC;
        tolerance       1e-07;
        relTol          0.05;
    }

    p_rghFinal
    {
        $p_rgh;
        relTol          0;
    }

    U
    {
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-06;
        relTol          0;
    }
}

PIMPLE
{
    momentumPredictor   no;
    nOuterCorrectors    1;
    nCorrectors         3;
    nNonOrthogonalCorrectors 0;
}

relaxationFactors
{
    equations
    {
        ".*" 1;
    }
}


// ************************************************************************* //
"#;
    /// system/fvSchemes
    const FV_SCHEMES: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
    object      fvSchemes;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

ddtSchemes
{
    default         Euler;
}

gradSchemes
{
    default         Gauss linear;
}

divSchemes
{
    div(rhoPhi,U)  Gauss linearUpwind grad(U);
    div(phi,alpha)  Gauss vanLeer;
    div(phirb,alpha) Gauss linear;
    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;
}

laplacianSchemes
{
    default         Gauss linear corrected;
}

interpolationSchemes
{
    default         linear;
}

snGradSchemes
{
    default         corrected;
}


// ************************************************************************* //
"#;
    /// system/blockMeshDict
    const BLOCK_MESH_DICT: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      blockMeshDict;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

scale   0.146;

vertices
(
    (0 0 0)
    (2 0 0)
    (2.16438 0 0)
    (4 0 0)
    (0 0.32876 0)
    (2 0.32876 0)
    (2.16438 0.32876 0)
    (4 0.32876 0)
    (0 4 0)
    (2 4 0)
    (2.16438 4 0)
    (4 4 0)
    (0 0 0.1)
    (2 0 0.1)
    (2.16438 0 0.1)
    (4 0 0.1)
    (0 0.32876 0.1)
    (2 0.32876 0.1)
    (2.16438 0.32876 0.1)
    (4 0.32876 0.1)
    (0 4 0.1)
    (2 4 0.1)
    (2.16438 4 0.1)
    (4 4 0.1)
);

blocks
(
    hex (0 1 5 4 12 13 17 16) (23 8 1) simpleGrading (1 1 1)
    hex (2 3 7 6 14 15 19 18) (19 8 1) simpleGrading (1 1 1)
    hex (4 5 9 8 16 17 21 20) (23 42 1) simpleGrading (1 1 1)
    hex (5 6 10 9 17 18 22 21) (4 42 1) simpleGrading (1 1 1)
    hex (6 7 11 10 18 19 23 22) (19 42 1) simpleGrading (1 1 1)
);

edges
(
);

boundary
(
    leftWall
    {
        type wall;
        faces
        (
            (0 12 16 4)
            (4 16 20 8)
        );
    }
    rightWall
    {
        type wall;
        faces
        (
            (7 19 15 3)
            (11 23 19 7)
        );
    }
    lowerWall
    {
        type wall;
        faces
        (
            (0 1 13 12)
            (1 5 17 13)
            (5 6 18 17)
            (2 14 18 6)
            (2 3 15 14)
        );
    }
    atmosphere
    {
        type patch;
        faces
        (
            (8 20 21 9)
            (9 21 22 10)
            (10 22 23 11)
        );
    }
);

mergePatchPairs
(
);

// ************************************************************************* //
"#;
    /// system/setFieldsDict
    const SET_FIELDS_DICT: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
    object      setFieldsDict;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

defaultFieldValues
(
    volScalarFieldValue alpha.water 0
);

regions
(
    boxToCell
    {
        box (0 0 -1) (0.1461 0.292 1);
        fieldValues
        (
            volScalarFieldValue alpha.water 1
        );
    }
);


// ************************************************************************* //
"#;
    /// constant/transportProperties
    const TRANSPORT_PROPERTIES: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "constant";
    object      transportProperties;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

phases (water air);

water
{
    transportModel  Newtonian;
    nu              1e-06;
    rho             1000;
}

air
{
    transportModel  Newtonian;
    nu              1.48e-05;
    rho             1;
}

sigma            0.07;

// ************************************************************************* //
"#;
    /// constant/g
    const G: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       uniformDimensionedVectorField;
    location    "constant";
    object      g;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

dimensions      [0 1 -2 0 0 0 0];
value           (0 -9.81 0);


// ************************************************************************* //
"#;
    /// 0/U
    const U: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       volVectorField;
    location    "0";
    object      U;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

dimensions      [0 1 -1 0 0 0 0];

internalField   uniform (0 0 0);

boundaryField
{
    leftWall
    {
        type            noSlip;
    }
    rightWall
    {
        type            noSlip;
    }
    lowerWall
    {
        type            noSlip;
    }
    atmosphere
    {
        type            pressureInletOutletVelocity;
        value           uniform (0 0 0);
    }
    defaultFaces
    {
        type            empty;
    }
}


// ************************************************************************* //
"#;
    /// 0/p_rgh
    const P_RGH: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       volScalarField;
    object      p_rgh;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

dimensions      [1 -1 -2 0 0 0 0];

internalField   uniform 0;

boundaryField
{
    leftWall
    {
        type            fixedFluxPressure;
        value           uniform 0;
    }

    rightWall
    {
        type            fixedFluxPressure;
        value           uniform 0;
    }

    lowerWall
    {
        type            fixedFluxPressure;
        value           uniform 0;
    }

    atmosphere
    {
        type            totalPressure;
        p0              uniform 0;
    }

    defaultFaces
    {
        type            empty;
    }
}

// ************************************************************************* //
"#;
    /// 0/alpha.water.orig
    const ALPHA_WATER_ORIG: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       volScalarField;
    object      alpha.water;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

dimensions      [0 0 0 0 0 0 0];

internalField   uniform 0;

boundaryField
{
    leftWall
    {
        type            zeroGradient;
    }

    rightWall
    {
        type            zeroGradient;
    }

    lowerWall
    {
        type            zeroGradient;
    }

    atmosphere
    {
        type            inletOutlet;
        inletValue      uniform 0;
        value           uniform 0;
    }

    defaultFaces
    {
        type            empty;
    }
}

// ************************************************************************* //
"#;

    fn parse_at(text: &str, origin: &str) -> Dict {
        Dict::parse(text, Path::new(origin)).unwrap_or_else(|e| panic!("{e}"))
    }

    fn parse(text: &str) -> Dict {
        parse_at(text, "/case/system/testDict")
    }

    /// The CaseFile error of parsing `text` at /case/system/testDict: (path, message).
    fn parse_err(text: &str) -> (String, String) {
        match Dict::parse(text, Path::new("/case/system/testDict")) {
            Err(e) => case_file(e),
            Ok(d) => panic!("expected an error, parsed {d:?}"),
        }
    }

    fn case_file(e: GritError) -> (String, String) {
        match e {
            GritError::CaseFile { path, message } => (path, message),
            other => panic!("expected GritError::CaseFile, got {other}"),
        }
    }

    /// 1-based line of the first `needle` in `text`.
    fn line_of(text: &str, needle: &str) -> usize {
        let at = text
            .find(needle)
            .unwrap_or_else(|| panic!("'{needle}' not in the text"));
        1 + text[..at].matches('\n').count()
    }

    fn words(t: &[Token]) -> Vec<String> {
        t.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn control_dict_values_and_missing_sinclude() {
        // /case/system has no `sampling`: `#sinclude "sampling"` reads nothing
        let d = parse_at(CONTROL_DICT, "/nonexistent/case/system/controlDict");
        assert_eq!(d.file(), Path::new("/nonexistent/case/system/controlDict"));
        assert_eq!(
            d.dict("FoamFile").unwrap().word("object").unwrap(),
            "controlDict"
        );
        assert_eq!(
            d.dict("FoamFile").unwrap().word("location").unwrap(),
            "system"
        );
        assert_eq!(d.word("application").unwrap(), "interFoam");
        assert_eq!(d.word("writeControl").unwrap(), "adjustable");
        assert_eq!(d.scalar("endTime").unwrap(), 1.0);
        assert_eq!(d.scalar("deltaT").unwrap(), 0.001);
        assert_eq!(d.scalar("writeInterval").unwrap(), 0.05);
        assert_eq!(d.scalar("maxCo").unwrap(), 1.0);
        assert_eq!(d.scalar("maxAlphaCo").unwrap(), 1.0);
        assert_eq!(d.label("writePrecision").unwrap(), 6);
        assert!(d.switch("adjustTimeStep").unwrap());
        assert!(d.switch("runTimeModifiable").unwrap());
        assert!(!d.switch("writeCompression").unwrap());
        assert_eq!(d.opt_scalar("maxDeltaT").unwrap(), Some(1.0));
        assert_eq!(d.opt_scalar("nothing").unwrap(), None);
        assert!(!d.contains("functions"));
        let keys: Vec<&str> = d.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys.first(), Some(&"FoamFile"));
        assert_eq!(keys.last(), Some(&"maxDeltaT"));
        assert_eq!(keys.len(), 20);
        let end = d.get("endTime").unwrap();
        assert_eq!(end.line, line_of(CONTROL_DICT, "endTime         1"));
        assert!(!end.pattern);
        assert_eq!(
            d.locate("endTime"),
            format!("/nonexistent/case/system/controlDict:{}", end.line)
        );
        assert_eq!(d.locate("nothing"), "/nonexistent/case/system/controlDict");
    }

    #[test]
    fn control_dict_includes_sampling() {
        let dir = tempfile::tempdir().unwrap();
        let system = dir.path().join("system");
        std::fs::create_dir(&system).unwrap();
        std::fs::write(system.join("controlDict"), CONTROL_DICT).unwrap();
        std::fs::write(system.join("sampling"), SAMPLING).unwrap();
        let d = Dict::read(&system.join("controlDict")).unwrap();
        // the included file's FoamFile header does not replace the including one's
        assert_eq!(
            d.dict("FoamFile").unwrap().word("object").unwrap(),
            "controlDict"
        );
        assert_eq!(d.scalar("endTime").unwrap(), 1.0);
        let sets = d.dict("functions").unwrap().dict("sampleSets").unwrap();
        assert_eq!(sets.word("type").unwrap(), "sets");
        assert_eq!(sets.label("writeInterval").unwrap(), 1);
        assert_eq!(
            words(sets.tokens("fields").unwrap()),
            ["(", "alpha.water", ")"]
        );
        let e = sets.get("setFormat").unwrap();
        assert_eq!(e.file(), system.join("sampling"));
        assert_eq!(e.line, line_of(SAMPLING, "setFormat"));
        assert_eq!(
            sets.locate("setFormat"),
            format!("{}:{}", system.join("sampling").display(), e.line)
        );
        let gauges: Vec<&Dict> = sets
            .tokens("sets")
            .unwrap()
            .iter()
            .filter_map(|t| match t {
                Token::Dict(g) => Some(g),
                _ => None,
            })
            .collect();
        assert_eq!(gauges.len(), 2);
        assert_eq!(gauges[1].vector("end").unwrap(), [0.2, 0.55, 0.005]);
        assert_eq!(gauges[0].label("nPoints").unwrap(), 100);
    }

    #[test]
    fn fv_solution_patterns_and_variables() {
        let d = parse(FV_SOLUTION);
        let solvers = d.dict("solvers").unwrap();
        let alpha = solvers
            .get("alpha.water")
            .expect("\"alpha.water.*\" matches alpha.water");
        assert!(alpha.pattern);
        assert_eq!(alpha.key, "alpha.water.*");
        let Value::Dict(alpha) = &alpha.value else {
            panic!("alpha.water is a dictionary")
        };
        assert_eq!(alpha.label("nAlphaCorr").unwrap(), 2);
        assert_eq!(alpha.label("nAlphaSubCycles").unwrap(), 1);
        assert_eq!(alpha.scalar("cAlpha").unwrap(), 1.0);
        assert!(alpha.switch("MULESCorr").unwrap());
        assert_eq!(alpha.label("nLimiterIter").unwrap(), 5);
        assert_eq!(alpha.scalar("tolerance").unwrap(), 1e-8);
        // the same entry through dict(), for alpha.waterFinal too; a full match only
        assert_eq!(
            solvers
                .dict("alpha.waterFinal")
                .unwrap()
                .word("smoother")
                .unwrap(),
            "symGaussSeidel"
        );
        assert!(solvers.get("xalpha.water").is_none());
        assert_eq!(
            solvers
                .dict("pcorrFinal")
                .unwrap()
                .scalar("tolerance")
                .unwrap(),
            1e-5
        );
        let p = solvers.dict("p_rgh").unwrap();
        assert_eq!(p.scalar("tolerance").unwrap(), 1e-7);
        assert_eq!(p.scalar("relTol").unwrap(), 0.05);
        // `$p_rgh;` copies p_rgh's entries, then relTol 0 replaces its relTol in place
        let fin = solvers.dict("p_rghFinal").unwrap();
        assert_eq!(fin.scalar("tolerance").unwrap(), 1e-7);
        assert_eq!(fin.scalar("relTol").unwrap(), 0.0);
        assert_eq!(fin.word("solver").unwrap(), "PCG");
        assert_eq!(fin.word("preconditioner").unwrap(), "DIC");
        let keys: Vec<&str> = fin.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["solver", "preconditioner", "tolerance", "relTol"]);
        assert_eq!(
            fin.get("relTol").unwrap().line,
            line_of(FV_SOLUTION, "relTol          0;\n    }\n\n    U")
        );
        assert_eq!(
            solvers.dict("U").unwrap().scalar("tolerance").unwrap(),
            1e-6
        );
        let pimple = d.dict("PIMPLE").unwrap();
        assert!(!pimple.switch("momentumPredictor").unwrap());
        assert_eq!(pimple.label("nOuterCorrectors").unwrap(), 1);
        assert_eq!(pimple.label("nCorrectors").unwrap(), 3);
        assert_eq!(pimple.label("nNonOrthogonalCorrectors").unwrap(), 0);
        let eq = d
            .dict("relaxationFactors")
            .unwrap()
            .dict("equations")
            .unwrap();
        assert_eq!(eq.scalar("U").unwrap(), 1.0);
        assert_eq!(eq.scalar("alpha.water").unwrap(), 1.0);
    }

    #[test]
    fn fv_schemes_words() {
        let d = parse(FV_SCHEMES);
        assert_eq!(
            d.dict("ddtSchemes").unwrap().word("default").unwrap(),
            "Euler"
        );
        let div = d.dict("divSchemes").unwrap();
        assert_eq!(
            words(div.tokens("div(rhoPhi,U)").unwrap()),
            ["Gauss", "linearUpwind", "grad(U)"]
        );
        assert_eq!(
            words(div.tokens("div(phi,alpha)").unwrap()),
            ["Gauss", "vanLeer"]
        );
        assert_eq!(
            words(div.tokens("div(((rho*nuEff)*dev2(T(grad(U)))))").unwrap()),
            ["Gauss", "linear"]
        );
        assert_eq!(div.entries().len(), 4);
        let lap = d.dict("laplacianSchemes").unwrap();
        assert_eq!(
            words(lap.tokens("default").unwrap()),
            ["Gauss", "linear", "corrected"]
        );
        assert_eq!(
            d.dict("snGradSchemes").unwrap().word("default").unwrap(),
            "corrected"
        );
        assert_eq!(
            d.dict("interpolationSchemes")
                .unwrap()
                .word("default")
                .unwrap(),
            "linear"
        );
    }

    #[test]
    fn block_mesh_dict_lists() {
        let d = parse(BLOCK_MESH_DICT);
        assert_eq!(d.scalar("scale").unwrap(), 0.146);
        let v = d.tokens("vertices").unwrap();
        assert_eq!(v.len(), 2 + 24 * 5);
        let vertices = list(v, "vector", vector_item).unwrap();
        assert_eq!(vertices.len(), 24);
        assert_eq!(vertices[2], [2.16438, 0.0, 0.0]);
        assert_eq!(vertices[23], [4.0, 4.0, 0.1]);
        let blocks = d.tokens("blocks").unwrap();
        let hexes = blocks
            .iter()
            .filter(|t| **t == Token::Word("hex".into()))
            .count();
        let gradings = blocks
            .iter()
            .filter(|t| **t == Token::Word("simpleGrading".into()))
            .count();
        assert_eq!((hexes, gradings), (5, 5));
        assert_eq!(
            show(&blocks[..23]),
            "(hex (0 1 5 4 12 13 17 16) (23 8 1) simpleGrading (1 1 1)"
        );
        assert_eq!(words(d.tokens("edges").unwrap()), ["(", ")"]);
        assert_eq!(words(d.tokens("mergePatchPairs").unwrap()), ["(", ")"]);
        let boundary = d.tokens("boundary").unwrap();
        let mut patches = Vec::new();
        for w in boundary.windows(2) {
            if let [Token::Word(name), Token::Dict(p)] = w {
                patches.push((name.as_str(), p));
            }
        }
        let names: Vec<&str> = patches.iter().map(|p| p.0).collect();
        assert_eq!(names, ["leftWall", "rightWall", "lowerWall", "atmosphere"]);
        assert_eq!(boundary.len(), 2 + 2 * 4);
        let (_, lower) = patches[2];
        assert_eq!(lower.word("type").unwrap(), "wall");
        assert_eq!(patches[3].1.word("type").unwrap(), "patch");
        let faces = lower.tokens("faces").unwrap();
        assert_eq!(faces.len(), 2 + 5 * 6);
        assert_eq!(show(&faces[1..7]), "(0 1 13 12)");
        // messages about a patch name it and its line
        assert_eq!(lower.meta.name, "boundary.lowerWall");
        assert_eq!(
            lower.locate("type"),
            format!(
                "/case/system/testDict:{}",
                line_of(BLOCK_MESH_DICT, "lowerWall") + 2
            )
        );
    }

    #[test]
    fn set_fields_dict() {
        let d = parse(SET_FIELDS_DICT);
        assert_eq!(
            words(d.tokens("defaultFieldValues").unwrap()),
            ["(", "volScalarFieldValue", "alpha.water", "0", ")"]
        );
        let regions = d.tokens("regions").unwrap();
        let [Token::Punct('('), Token::Word(kind), Token::Dict(b), Token::Punct(')')] = regions
        else {
            panic!("one boxToCell region: {regions:?}")
        };
        assert_eq!(kind, "boxToCell");
        assert_eq!(show(b.tokens("box").unwrap()), "(0 0 -1) (0.1461 0.292 1)");
        assert_eq!(
            words(b.tokens("fieldValues").unwrap()),
            ["(", "volScalarFieldValue", "alpha.water", "1", ")"]
        );
    }

    #[test]
    fn transport_properties_and_g() {
        let t = parse(TRANSPORT_PROPERTIES);
        assert_eq!(
            words(t.tokens("phases").unwrap()),
            ["(", "water", "air", ")"]
        );
        let water = t.dict("water").unwrap();
        assert_eq!(water.word("transportModel").unwrap(), "Newtonian");
        assert_eq!(water.scalar("nu").unwrap(), 1e-6);
        assert_eq!(water.scalar("rho").unwrap(), 1000.0);
        assert_eq!(t.dict("air").unwrap().scalar("nu").unwrap(), 1.48e-5);
        assert_eq!(t.dict("air").unwrap().scalar("rho").unwrap(), 1.0);
        assert_eq!(t.scalar("sigma").unwrap(), 0.07);
        let g = parse(G);
        assert_eq!(
            g.dict("FoamFile").unwrap().word("class").unwrap(),
            "uniformDimensionedVectorField"
        );
        assert_eq!(show(g.tokens("dimensions").unwrap()), "[0 1 -2 0 0 0 0]");
        assert_eq!(g.vector("value").unwrap(), [0.0, -9.81, 0.0]);
        assert_eq!(
            g.field("value").unwrap(),
            FieldValue::UniformVector([0.0, -9.81, 0.0])
        );
        // older files write dimensioned values: the number or vector is read
        let old = parse("nu nu [0 2 -1 0 0 0 0] 1e-06;\nrho [1 -3 0 0 0 0 0] 1000;\ng [0 1 -2 0 0 0 0] (0 0 -9.81);");
        assert_eq!(old.scalar("nu").unwrap(), 1e-6);
        assert_eq!(old.scalar("rho").unwrap(), 1000.0);
        assert_eq!(old.vector("g").unwrap(), [0.0, 0.0, -9.81]);
    }

    #[test]
    fn u_p_rgh_and_alpha_fields() {
        let u = parse_at(U, "/case/0/U");
        assert_eq!(
            u.dict("FoamFile").unwrap().word("class").unwrap(),
            "volVectorField"
        );
        assert_eq!(show(u.tokens("dimensions").unwrap()), "[0 1 -1 0 0 0 0]");
        assert_eq!(
            u.field("internalField").unwrap(),
            FieldValue::UniformVector([0.0; 3])
        );
        let bf = u.dict("boundaryField").unwrap();
        let patches: Vec<&str> = bf.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(
            patches,
            [
                "leftWall",
                "rightWall",
                "lowerWall",
                "atmosphere",
                "defaultFaces"
            ]
        );
        assert_eq!(bf.dict("leftWall").unwrap().word("type").unwrap(), "noSlip");
        let atm = bf.dict("atmosphere").unwrap();
        assert_eq!(atm.word("type").unwrap(), "pressureInletOutletVelocity");
        assert_eq!(
            atm.field("value").unwrap(),
            FieldValue::UniformVector([0.0; 3])
        );
        assert_eq!(atm.opt_field("inletValue").unwrap(), None);
        assert_eq!(
            bf.dict("defaultFaces").unwrap().word("type").unwrap(),
            "empty"
        );

        let p = parse_at(P_RGH, "/case/0/p_rgh");
        assert_eq!(show(p.tokens("dimensions").unwrap()), "[1 -1 -2 0 0 0 0]");
        assert_eq!(
            p.field("internalField").unwrap(),
            FieldValue::UniformScalar(0.0)
        );
        let bf = p.dict("boundaryField").unwrap();
        let atm = bf.dict("atmosphere").unwrap();
        assert_eq!(atm.word("type").unwrap(), "totalPressure");
        assert_eq!(atm.field("p0").unwrap(), FieldValue::UniformScalar(0.0));
        let wall = bf.dict("lowerWall").unwrap();
        assert_eq!(wall.word("type").unwrap(), "fixedFluxPressure");
        assert_eq!(
            wall.opt_field("value").unwrap(),
            Some(FieldValue::UniformScalar(0.0))
        );

        let a = parse_at(ALPHA_WATER_ORIG, "/case/0/alpha.water.orig");
        assert_eq!(
            a.dict("FoamFile").unwrap().word("object").unwrap(),
            "alpha.water"
        );
        assert_eq!(show(a.tokens("dimensions").unwrap()), "[0 0 0 0 0 0 0]");
        let atm = a.dict("boundaryField").unwrap().dict("atmosphere").unwrap();
        assert_eq!(atm.word("type").unwrap(), "inletOutlet");
        assert_eq!(
            atm.field("inletValue").unwrap(),
            FieldValue::UniformScalar(0.0)
        );
        assert_eq!(atm.field("value").unwrap(), FieldValue::UniformScalar(0.0));
    }

    #[test]
    fn nonuniform_fields() {
        let d = parse(
            "a nonuniform List<scalar> 3(1 2 3);\n\
             b nonuniform List<scalar> 3{0.5};\n\
             c nonuniform List<vector> 2((1 2 3) (4 -5 6e-1));\n\
             d nonuniform List<vector> 2{(1 0 0)};\n\
             e nonuniform List<scalar> 0();\n\
             f nonuniform List<scalar>\n4\n(\n1\n2\n3\n4\n)\n;\n\
             g uniform 2.5;\n\
             h 7;\n",
        );
        assert_eq!(
            d.field("a").unwrap(),
            FieldValue::Scalars(vec![1.0, 2.0, 3.0])
        );
        assert_eq!(d.field("b").unwrap(), FieldValue::Scalars(vec![0.5; 3]));
        assert_eq!(
            d.field("c").unwrap(),
            FieldValue::Vectors(vec![[1.0, 2.0, 3.0], [4.0, -5.0, 0.6]])
        );
        assert_eq!(
            d.field("d").unwrap(),
            FieldValue::Vectors(vec![[1.0, 0.0, 0.0]; 2])
        );
        assert_eq!(d.field("e").unwrap(), FieldValue::Scalars(vec![]));
        assert_eq!(
            d.field("f").unwrap(),
            FieldValue::Scalars(vec![1.0, 2.0, 3.0, 4.0])
        );
        assert_eq!(d.field("g").unwrap(), FieldValue::UniformScalar(2.5));
        assert_eq!(d.field("h").unwrap(), FieldValue::UniformScalar(7.0));
        assert_eq!(
            words(d.tokens("b").unwrap()),
            ["nonuniform", "List<scalar>", "3", "{", "0.5", "}"]
        );
        let bad = parse(
            "a nonuniform List<scalar> 3(1 2);\n\
             b uniform abc;\n\
             c nonuniform List<tensor> 1((1 2 3 4 5 6 7 8 9));\n\
             d nonuniform List<vector> 2((1 2 3) 4);\n\
             e nonuniform List<scalar> 2{1 2};\n\
             f nonuniform List<scalar> -2(1 2);\n",
        );
        let msg = |k: &str| case_file(bad.field(k).unwrap_err());
        assert_eq!(
            msg("a"),
            (
                "/case/system/testDict:1".into(),
                "a: the list says 3 values but holds 2: correct its size or its values".into()
            )
        );
        let (path, m) = msg("b");
        assert_eq!(path, "/case/system/testDict:2");
        assert!(m.contains("found 'uniform abc'"), "{m}");
        assert!(msg("c").1.contains("found 'List<tensor>'"));
        assert!(
            msg("d").1.contains("value 2 of the list is not a vector"),
            "{:?}",
            msg("d")
        );
        assert!(
            msg("e").1.contains("expected one number in `2{...}`"),
            "{:?}",
            msg("e")
        );
        assert!(msg("f").1.contains("list size must be an integer"));
        assert_eq!(bad.opt_field("zz").unwrap(), None);
    }

    #[test]
    fn big_fields_parse_in_linear_time() {
        let n = 300_000;
        let mut text = format!("internalField nonuniform List<scalar> {n}\n(\n");
        for i in 0..n {
            text.push_str(&format!("{}\n", i as f64 * 1e-3));
        }
        text.push_str(")\n;\nU nonuniform List<vector> 100000\n(\n");
        for i in 0..100_000 {
            text.push_str(&format!("({i} -{i}.5 1e-07)\n"));
        }
        text.push_str(");\n");
        let start = std::time::Instant::now();
        let d = parse(&text);
        let FieldValue::Scalars(s) = d.field("internalField").unwrap() else {
            panic!("scalars")
        };
        let FieldValue::Vectors(v) = d.field("U").unwrap() else {
            panic!("vectors")
        };
        let took = start.elapsed().as_secs_f64();
        assert_eq!((s.len(), v.len()), (n, 100_000));
        assert_eq!(s[n - 1], (n - 1) as f64 * 1e-3);
        assert_eq!(v[99_999], [99_999.0, -99_999.5, 1e-7]);
        // linear: well under a second in release; a quadratic parser takes hours
        assert!(took < 30.0, "800k values took {took:.1} s");
    }

    #[test]
    fn variables_in_scope_order() {
        let d = parse(
            "x 5;\n\
             v (1 2 3);\n\
             alpha.water 0.25;\n\
             outer { x 6; inner { y $x; z $..x; w $...x; r $:x; s $v; } }\n\
             a { b { c 7; } }\n\
             dotted $a.b.c;\n\
             dw $alpha.water;\n\
             colon $:a.b.c;\n\
             slash $/a/b/c;\n\
             braces ${x};\n\
             up { k $../x; d { m $../../x; } }\n\
             copy $a;\n\
             spliced { $a; n 1; }\n\
             listed ( $v 4 );\n",
        );
        let inner = d.dict("outer").unwrap().dict("inner").unwrap();
        assert_eq!(inner.scalar("y").unwrap(), 6.0, "the nearest enclosing x");
        assert_eq!(inner.scalar("z").unwrap(), 6.0, "$..x: one level up");
        assert_eq!(inner.scalar("w").unwrap(), 5.0, "$...x: two levels up");
        assert_eq!(inner.scalar("r").unwrap(), 5.0, "$:x: the top level");
        assert_eq!(inner.vector("s").unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(d.scalar("dotted").unwrap(), 7.0);
        assert_eq!(d.scalar("dw").unwrap(), 0.25, "a key with a dot");
        assert_eq!(d.scalar("colon").unwrap(), 7.0);
        assert_eq!(d.scalar("slash").unwrap(), 7.0);
        assert_eq!(d.scalar("braces").unwrap(), 5.0);
        let up = d.dict("up").unwrap();
        assert_eq!(up.scalar("k").unwrap(), 5.0);
        assert_eq!(up.dict("d").unwrap().scalar("m").unwrap(), 5.0);
        // `key $dict;` is a copy of the dictionary
        let copy = d.dict("copy").unwrap();
        assert_eq!(copy.dict("b").unwrap().scalar("c").unwrap(), 7.0);
        assert_eq!(copy.meta.name, "copy");
        let spliced = d.dict("spliced").unwrap();
        assert_eq!(spliced.dict("b").unwrap().label("c").unwrap(), 7);
        assert_eq!(spliced.label("n").unwrap(), 1);
        assert_eq!(show(d.tokens("listed").unwrap()), "((1 2 3) 4)");

        let text = "a 1;\nb { c $missing; }\n";
        let (path, m) = parse_err(text);
        assert_eq!(path, "/case/system/testDict:2");
        assert!(m.contains("variable '$missing' is not defined"), "{m}");
        // only the entries above: OpenFOAM expands while reading
        assert_eq!(parse_err("b $a;\na 1;\n").0, "/case/system/testDict:1");
        let (path, m) = parse_err("a 1;\nb\n{\n    $a;\n}\n");
        assert_eq!(path, "/case/system/testDict:4");
        assert!(m.contains("must name a dictionary"), "{m}");
        assert!(parse_err("a { b $...x; }")
            .1
            .contains("goes above the top of the file"));
        assert!(parse_err("a { b $../../x; }")
            .1
            .contains("goes above the top of the file"));
        assert!(parse_err("a $;").1.contains("without a variable name"));
    }

    #[test]
    fn include_variants() {
        let dir = tempfile::tempdir().unwrap();
        let case = dir.path();
        for d in ["system/sub", "constant", "etc/caseDicts"] {
            std::fs::create_dir_all(case.join(d)).unwrap();
        }
        let write = |name: &str, text: &str| std::fs::write(case.join(name), text).unwrap();
        write(
            "system/inc",
            "FoamFile { object inc; }\nx 1;\ny { z 2; }\n#include \"sub/inc2\"\n",
        );
        // relative to the including file (system/sub), not to the top file
        write("system/sub/inc2", "#include \"inc3\"\nw 4;\n");
        write("system/sub/inc3", "v $x;\n");
        write("constant/params", "rho 1000;\n");
        write(
            "etc/caseDicts/constraints",
            "cyclic { type cyclic; }\nempty { type empty; }\n",
        );
        write("system/self", "#include \"self\"\n");
        let top = "FoamFile { object top; }\n\
                   a 0;\n\
                   #include \"inc\"\n\
                   b $y;\n\
                   #sinclude \"absent\"\n\
                   #includeIfPresent \"absent\"\n\
                   #include \"<case>/constant/params\"\n\
                   c { #include \"$FOAM_CASE/constant/params\" }\n\
                   bf { #includeEtc \"caseDicts/constraints\" }\n";
        let origin = case.join("system/top");
        let d = Dict::parse_with_etc(top, &origin, &case.join("etc")).unwrap();
        assert_eq!(d.dict("FoamFile").unwrap().word("object").unwrap(), "top");
        assert_eq!(d.scalar("x").unwrap(), 1.0);
        assert_eq!(d.dict("b").unwrap().scalar("z").unwrap(), 2.0);
        assert_eq!(d.scalar("v").unwrap(), 1.0);
        assert_eq!(d.scalar("w").unwrap(), 4.0);
        assert_eq!(d.get("w").unwrap().file(), case.join("system/sub/inc2"));
        assert_eq!(
            d.locate("w"),
            format!("{}:2", case.join("system/sub/inc2").display())
        );
        assert_eq!(d.scalar("rho").unwrap(), 1000.0);
        assert_eq!(d.dict("c").unwrap().scalar("rho").unwrap(), 1000.0);
        assert_eq!(
            d.dict("bf")
                .unwrap()
                .dict("empty")
                .unwrap()
                .word("type")
                .unwrap(),
            "empty"
        );
        let keys: Vec<&str> = d.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(
            keys,
            ["FoamFile", "a", "x", "y", "v", "w", "b", "rho", "c", "bf"]
        );

        let err = |text: &str| {
            case_file(Dict::parse_with_etc(text, &origin, &case.join("etc")).unwrap_err())
        };
        let origin_at = |line: usize| format!("{}:{line}", origin.display());
        let (path, m) = err("a 1;\n#include \"missing\"\n");
        assert_eq!(path, origin_at(2));
        assert!(m.contains("#include \"missing\": cannot read"), "{m}");
        assert!(
            m.contains(&case.join("system/missing").display().to_string()),
            "{m}"
        );
        let (path, m) = err("\n\n#includeEtc \"caseDicts/nothing\"\n");
        assert_eq!(path, origin_at(3));
        assert!(
            m.contains(&case.join("etc/caseDicts/nothing").display().to_string()),
            "{m}"
        );
        let (path, m) = err("#include \"self\"\n");
        assert_eq!(path, format!("{}:1", case.join("system/self").display()));
        assert!(m.contains("nested deeper than 32"), "{m}");
        let (path, m) = err("\n#include \"$GRIT_TEST_UNSET_VARIABLE/x\"\n");
        assert_eq!(path, origin_at(2));
        assert!(m.contains("'$GRIT_TEST_UNSET_VARIABLE'"), "{m}");
        assert!(err("#include ;").1.contains("needs a file name"));
        // an error inside an included file names that file and line
        write("system/broken", "a 1;\nb { c 2 }\n");
        let (path, m) = err("#include \"broken\"\n");
        assert_eq!(path, format!("{}:2", case.join("system/broken").display()));
        assert!(m.contains("missing ';' after the value of 'c'"), "{m}");
        // Dict::read: a missing file, a compressed one
        let e = case_file(Dict::read(&case.join("system/none")).unwrap_err());
        assert!(e.1.contains("cannot read this file"), "{e:?}");
        write("system/field.gz", "");
        let e = case_file(Dict::read(&case.join("system/field")).unwrap_err());
        assert!(e.1.contains("gunzip"), "{e:?}");
    }

    #[test]
    fn repeated_keys_replace_and_dictionaries_merge() {
        let d = parse("a 1;\nb { x 1; y 2; }\nc 3;\na 2;\nb { y 3; z 4; }\n");
        let keys: Vec<&str> = d.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["a", "b", "c"]);
        assert_eq!(d.scalar("a").unwrap(), 2.0);
        assert_eq!(d.get("a").unwrap().line, 4);
        let b = d.dict("b").unwrap();
        assert_eq!(
            (
                b.scalar("x").unwrap(),
                b.scalar("y").unwrap(),
                b.scalar("z").unwrap()
            ),
            (1.0, 3.0, 4.0)
        );
        // an exact key wins over any pattern; patterns from the last to the first
        let p = parse("\"a.*\" 1;\nab 2;\n\"ab.*\" 3;\n\"(x|y)\" 4;\n");
        assert_eq!(p.scalar("ab").unwrap(), 2.0);
        assert_eq!(p.scalar("abc").unwrap(), 3.0);
        assert_eq!(p.scalar("ac").unwrap(), 1.0);
        assert_eq!(p.scalar("y").unwrap(), 4.0);
        assert!(p.get("xy").is_none());
        assert!(p.get("b").is_none());
        // the pattern entry by its own text
        assert_eq!(p.scalar("(x|y)").unwrap(), 4.0);
    }

    #[test]
    fn other_directives() {
        let d = parse(
            "#inputMode merge\n\
             a 1; b 2; c3 3; c4 4;\n\
             #remove b\n\
             #remove (\"c.*\")\n\
             code #{ int x = 1; // not a comment\n return; #};\n\
             s \"say \\\"hi\\\" \\(x\\)\";\n\
             d 4;\n",
        );
        let keys: Vec<&str> = d.entries().iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["a", "code", "s", "d"]);
        assert_eq!(
            d.word("code").unwrap(),
            " int x = 1; // not a comment\n return; "
        );
        assert_eq!(d.word("s").unwrap(), "say \"hi\" \\(x\\)");
        assert_eq!(d.get("d").unwrap().line, 8);
        for directive in ["calc", "codeStream", "eval", "if", "includeFunc"] {
            let (path, m) = parse_err(&format!("a 1;\n\n#{directive} \"1 + 2\";\n"));
            assert_eq!(path, "/case/system/testDict:3", "#{directive}");
            assert_eq!(
                m,
                format!("'#{directive}' is not supported by grit: replace it by its value")
            );
        }
        let (path, m) = parse_err("a 1;\nb #calc \"$a + 1\";\n");
        assert_eq!(path, "/case/system/testDict:2");
        assert_eq!(
            m,
            "'#calc' is not supported by grit: replace it by its value"
        );
        let (path, m) = parse_err("a\n#eval{ 1 + 2 };\n");
        assert_eq!(path, "/case/system/testDict:2");
        assert!(m.contains("'#eval' is not supported by grit"), "{m}");
        assert!(parse_err("a #include \"b\";")
            .1
            .contains("put it between entries"));
        assert!(parse_err("#remove ;").1.contains("needs a keyword"));
    }

    #[test]
    fn syntax_errors_name_the_line() {
        let cases: &[(&str, usize, &str)] = &[
            // unbalanced braces: the line where the block opened
            (
                "a 1;\nsolvers\n{\n    p { x 1; }\n",
                3,
                "'{' of 'solvers' is not closed by the end of the file",
            ),
            (
                "a\n{\n    b\n    {\n        c 1;\n    }\n",
                2,
                "'{' of 'a' is not closed",
            ),
            (
                "a\n{\n    b\n    {\n        c 1;\n",
                4,
                "'{' of 'a.b' is not closed",
            ),
            ("a 1;\n}\n", 2, "'}' closes no block"),
            // missing ';' before '}': the key
            (
                "d\n{\n    relTol 0\n}\n",
                3,
                "missing ';' after the value of 'relTol' (before the '}' at line 4)",
            ),
            ("d { a 1; b }", 1, "missing ';' after the value of 'b'"),
            ("endTime 1", 1, "the value of 'endTime' is not ended by ';'"),
            // unbalanced lists: the line of the '(' or '['
            (
                "faces\n(\n    (0 1 2 3)\n;\n",
                2,
                "'(' in the value of 'faces' is not closed before the ';' at line 4",
            ),
            (
                "d {\n faces ( (0 1 2 3\n );\n}\n",
                2,
                "'(' in the value of 'faces' is not closed before the ';' at line 3",
            ),
            (
                "d { x (1 2\n}\n",
                1,
                "'(' in the value of 'x' is not closed before the '}' at line 2",
            ),
            ("x (1 2", 1, "not closed by the end of the file"),
            (
                "dims\n[0 1 0 0 0 0 0);\n",
                2,
                "')' in the value of 'dims' does not match the '[' opened at line 2",
            ),
            ("x 1 2);\n", 1, "')' in the value of 'x' closes no list"),
            (
                "a 1;\n\"unterminated;\nb 2;\n",
                2,
                "string is not closed on its line",
            ),
            ("a 1;\n/* open\n comment\n", 2, "comment '/*' is not closed"),
            ("a 1;\n(x);\n", 2, "expected a keyword, found '('"),
            (
                "a 1;\n\n\"(x\" 1;\n",
                3,
                "is not a valid regular expression",
            ),
            (
                "a 1;\ncode #{ no end\n",
                2,
                "verbatim block '#{' is not closed",
            ),
            ("a ${x\n;", 1, "'${' is not closed"),
            ("a 1;\n# include \"x\"\n", 2, "'#' without a directive name"),
            (
                "FoamFile\n{\n    version 2.0;\n    format binary;\n}\n",
                4,
                "binary format is not supported by grit",
            ),
        ];
        for (text, line, expected) in cases {
            let (path, message) = parse_err(text);
            assert_eq!(
                path,
                format!("/case/system/testDict:{line}"),
                "{text:?}: {message}"
            );
            assert!(
                message.contains(expected),
                "{text:?}: '{message}' lacks '{expected}'"
            );
        }
    }

    #[test]
    fn accessors_report_wrong_types_and_missing_keys() {
        let text = "maxCo abc;\nn -1;\nf 1.5;\nsw maybe;\nv (1 2);\nd { x 1; }\nw a b;\nt 1;\n";
        let d = parse(text);
        let e = |r: GritError| case_file(r);
        let at = |line: usize| format!("/case/system/testDict:{line}");
        assert_eq!(
            e(d.scalar("maxCo").unwrap_err()),
            (at(1), "maxCo: expected a number, found 'abc'".into())
        );
        assert_eq!(
            e(d.label("n").unwrap_err()),
            (
                at(2),
                "n: expected a non-negative integer, found '-1'".into()
            )
        );
        assert_eq!(
            e(d.label("f").unwrap_err()).1,
            "f: expected a non-negative integer, found '1.5'"
        );
        assert_eq!(e(d.switch("sw").unwrap_err()).0, at(4));
        assert!(e(d.switch("sw").unwrap_err())
            .1
            .contains("expected a switch"));
        assert_eq!(
            e(d.vector("v").unwrap_err()),
            (at(5), "v: expected a vector (x y z), found '(1 2)'".into())
        );
        assert_eq!(e(d.tokens("d").unwrap_err()).0, at(6));
        assert!(e(d.scalar("d").unwrap_err())
            .1
            .contains("found a dictionary"));
        assert_eq!(
            e(d.dict("t").unwrap_err()),
            (
                at(8),
                "t: expected a dictionary `t { ... }`, found '1'".into()
            )
        );
        assert!(e(d.opt_dict("t").unwrap_err())
            .1
            .contains("expected a dictionary"));
        assert_eq!(d.opt_dict("none").unwrap().map(|_| ()), None);
        assert_eq!(
            e(d.word("w").unwrap_err()).1,
            "w: expected one word, found 'a b'"
        );
        assert!(d.opt_word("w").is_err());
        assert!(d.opt_label("n").is_err());
        assert!(d.opt_switch("sw").is_err());
        assert_eq!(d.opt_switch("none").unwrap(), None);
        assert_eq!(d.opt_label("t").unwrap(), Some(1));
        assert_eq!(d.opt_word("none").unwrap(), None);
        // missing keys: the dictionary's file, and its line for a block
        assert_eq!(
            e(d.scalar("endTime").unwrap_err()),
            (
                "/case/system/testDict".into(),
                "keyword 'endTime' is missing: add `endTime ...;`".into()
            )
        );
        let sub = d.dict("d").unwrap();
        assert_eq!(
            e(sub.scalar("tolerance").unwrap_err()),
            (
                at(6),
                "keyword 'tolerance' is missing in 'd': add `tolerance ...;`".into()
            )
        );
        assert_eq!(
            e(d.dict("solvers").unwrap_err()).1,
            "keyword 'solvers' is missing: add `solvers { ... }`"
        );
        assert_eq!(e(d.error("maxCo", "too big")), (at(1), "too big".into()));
        // switches
        let s = parse("a yes; b on; c true; d y; e no; f off; g false; h n; i none; j \"yes\";");
        let got: Vec<bool> = "abcdefghij"
            .chars()
            .map(|k| s.switch(&k.to_string()).unwrap())
            .collect();
        assert_eq!(
            got,
            [true, true, true, true, false, false, false, false, false, true]
        );
    }

    #[test]
    fn numbers_and_words() {
        let d = parse("a 1e-07; b -9.81; c +2; d .5; e 2.16438; f linearUpwind; g 1e; h -; i 3x; j -inf; k List<scalar>;");
        let num = |k: &str| d.tokens(k).unwrap()[0].clone();
        assert_eq!(num("a"), Token::Num(1e-7));
        assert_eq!(num("b"), Token::Num(-9.81));
        assert_eq!(num("c"), Token::Num(2.0));
        assert_eq!(num("d"), Token::Num(0.5));
        assert_eq!(num("e"), Token::Num(2.16438));
        for w in ["f", "g", "h", "i", "j", "k"] {
            assert!(matches!(num(w), Token::Word(_)), "{w}: {:?}", num(w));
        }
        assert_eq!(d.word("k").unwrap(), "List<scalar>");
        // comments anywhere, `;` right after a value, stray `;` and `};`
        let c = parse("a 1;// x\nb/* y */2;\n;\nd { e 3; };\nf \"// not a comment\";");
        assert_eq!(c.scalar("b").unwrap(), 2.0);
        assert_eq!(c.dict("d").unwrap().scalar("e").unwrap(), 3.0);
        assert_eq!(c.word("f").unwrap(), "// not a comment");
        assert_eq!(c.entries().len(), 4);
    }

    #[test]
    fn deep_nesting_is_refused() {
        let (_, m) = parse_err(&"a {".repeat(500));
        assert!(m.contains("nested deeper than 128"), "{m}");
        let (path, m) = parse_err(&format!("x {}", "(".repeat(200_000)));
        assert_eq!(path, "/case/system/testDict:1");
        assert!(m.contains("not closed by the end of the file"), "{m}");
        let deep = format!("x {}{};", "(".repeat(100_000), ")".repeat(100_000));
        assert_eq!(parse(&deep).tokens("x").unwrap().len(), 200_000);
    }

    /// Random byte edits of the damBreak dictionaries: Ok or Err, never a panic.
    #[test]
    fn fuzzed_dictionaries_never_panic() {
        const BYTES: &[u8] = b"{}()[];\"$#/*\\\n .-+e0123456789abc:<>";
        let texts = [
            CONTROL_DICT,
            SAMPLING,
            FV_SOLUTION,
            FV_SCHEMES,
            BLOCK_MESH_DICT,
            SET_FIELDS_DICT,
            TRANSPORT_PROPERTIES,
            G,
            U,
            P_RGH,
            ALPHA_WATER_ORIG,
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(1912);
        let (mut ok, mut err) = (0, 0);
        for round in 0..4000 {
            let mut b = texts[round % texts.len()].as_bytes().to_vec();
            for _ in 0..rng.gen_range(1..8) {
                let i = rng.gen_range(0..b.len());
                let c = if rng.gen_bool(0.7) {
                    BYTES[rng.gen_range(0..BYTES.len())]
                } else {
                    rng.gen()
                };
                match rng.gen_range(0..4) {
                    0 => b[i] = c,
                    1 => b.insert(i, c),
                    2 if b.len() > 1 => {
                        b.remove(i);
                    }
                    _ => {
                        let j = rng.gen_range(0..b.len());
                        b.truncate(i.max(j));
                    }
                }
                if b.is_empty() {
                    b.push(b'x');
                }
            }
            let text = String::from_utf8_lossy(&b).into_owned();
            let run = std::panic::catch_unwind(|| {
                Dict::parse(&text, Path::new("/nonexistent/fuzz/system/dict")).map(|d| {
                    // the accessors on whatever came out
                    for e in d.entries() {
                        let _ = (
                            d.scalar(&e.key),
                            d.field(&e.key),
                            d.vector(&e.key),
                            d.switch(&e.key),
                        );
                        let _ = (
                            d.label(&e.key),
                            d.word(&e.key),
                            d.dict(&e.key),
                            d.locate(&e.key),
                        );
                    }
                })
            });
            match run {
                Ok(Ok(())) => ok += 1,
                Ok(Err(_)) => err += 1,
                Err(_) => panic!("Dict::parse panicked on:\n{text}"),
            }
        }
        // both outcomes were exercised
        assert!(ok > 100 && err > 100, "ok {ok}, err {err}");
    }
}
