//! A cursor over an entry's tokens, for the lists of blockMeshDict and setFieldsDict.
use super::dict::{Dict, Token};
use crate::error::{GritError, Result};
use crate::vec3::Vec3;

pub struct Cursor<'a> {
    dict: &'a Dict,
    key: &'a str,
    tokens: &'a [Token],
    i: usize,
}

impl<'a> Cursor<'a> {
    /// The tokens of `key` in `dict`.
    pub fn new(dict: &'a Dict, key: &'a str) -> Result<Cursor<'a>> {
        Ok(Cursor {
            dict,
            key,
            tokens: dict.tokens(key)?,
            i: 0,
        })
    }

    /// An error at this entry.
    pub fn error(&self, message: impl Into<String>) -> GritError {
        self.dict.error(self.key, message)
    }

    fn found(&self) -> String {
        match self.tokens.get(self.i) {
            None => "the end of the entry".into(),
            Some(Token::Word(w)) => format!("'{w}'"),
            Some(Token::Str(s)) => format!("\"{s}\""),
            Some(Token::Num(x)) => format!("{x}"),
            Some(Token::Punct(c)) => format!("'{c}'"),
            Some(Token::Dict(_)) => "a { } block".into(),
        }
    }

    pub fn peek(&self) -> Option<&'a Token> {
        self.tokens.get(self.i)
    }

    pub fn done(&self) -> bool {
        self.i >= self.tokens.len()
    }

    pub fn at_punct(&self, c: char) -> bool {
        matches!(self.peek(), Some(Token::Punct(p)) if *p == c)
    }

    pub fn punct(&mut self, c: char) -> Result<()> {
        if self.at_punct(c) {
            self.i += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected '{c}', found {}", self.found())))
        }
    }

    pub fn num(&mut self) -> Result<f64> {
        match self.peek() {
            Some(Token::Num(x)) => {
                self.i += 1;
                Ok(*x)
            }
            _ => Err(self.error(format!("expected a number, found {}", self.found()))),
        }
    }

    pub fn label(&mut self) -> Result<usize> {
        let x = self.num()?;
        if x >= 0.0 && x.fract() == 0.0 && x < u32::MAX as f64 {
            Ok(x as usize)
        } else {
            self.i -= 1;
            Err(self.error(format!(
                "expected a non-negative whole number, found {}",
                self.found()
            )))
        }
    }

    pub fn word(&mut self) -> Result<&'a str> {
        match self.peek() {
            Some(Token::Word(w) | Token::Str(w)) => {
                self.i += 1;
                Ok(w)
            }
            _ => Err(self.error(format!("expected a word, found {}", self.found()))),
        }
    }

    /// `( x y z )`.
    pub fn vector(&mut self) -> Result<Vec3> {
        self.punct('(')?;
        let v = [self.num()?, self.num()?, self.num()?];
        self.punct(')')?;
        Ok(v)
    }

    /// `( a b ... )` of whole numbers.
    pub fn labels(&mut self) -> Result<Vec<usize>> {
        self.punct('(')?;
        let mut v = Vec::new();
        while !self.at_punct(')') {
            v.push(self.label()?);
        }
        self.punct(')')?;
        Ok(v)
    }

    pub fn dict(&mut self) -> Result<&'a Dict> {
        match self.peek() {
            Some(Token::Dict(d)) => {
                self.i += 1;
                Ok(d)
            }
            _ => Err(self.error(format!("expected a {{ }} block, found {}", self.found()))),
        }
    }
}
