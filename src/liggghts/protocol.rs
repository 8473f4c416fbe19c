//! Frames between grit and its LIGGGHTS worker process: `u32` length (little endian), then
//! a body written with [`Writer`] and read with [`Reader`]. The worker answers every
//! request with one frame that starts with `OK` or `ERR` (a recoverable error).
use std::io::{self, Read, Write};

/// Requests grit sends to the worker.
pub mod op {
    pub const OPEN: u8 = 1;
    pub const COMMANDS: u8 = 2;
    pub const GATHER: u8 = 3;
    pub const EXTERNAL_FORCES: u8 = 4;
    pub const CEMENT: u8 = 5;
    pub const COUNTS: u8 = 6;
    pub const PAIR_STATE: u8 = 7;
    pub const WALL_STATE: u8 = 8;
    pub const GLOBAL: u8 = 9;
    pub const TRACE: u8 = 10;
    pub const CLOSE: u8 = 11;
    pub const FIX_VECTOR: u8 = 12;
    pub const MESH_Z: u8 = 13;
    pub const SET_PAIR_STATES: u8 = 14;
    pub const MESH_STRESS: u8 = 15;
}
pub const OK: u8 = 0;
pub const ERR: u8 = 1;

#[derive(Default)]
pub struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn new(tag: u8) -> Self {
        Writer { buf: vec![tag] }
    }
    pub fn u8(mut self, v: u8) -> Self {
        self.buf.push(v);
        self
    }
    pub fn i64(mut self, v: i64) -> Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn f64(mut self, v: f64) -> Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn str(mut self, s: &str) -> Self {
        self.buf.extend_from_slice(&(s.len() as u32).to_le_bytes());
        self.buf.extend_from_slice(s.as_bytes());
        self
    }
    pub fn strs(mut self, v: &[String]) -> Self {
        self.buf.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for s in v {
            self = self.str(s);
        }
        self
    }
    pub fn f64s(mut self, v: &[f64]) -> Self {
        self.buf.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    pub fn i32s(mut self, v: &[i32]) -> Self {
        self.buf.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    pub fn send(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&(self.buf.len() as u32).to_le_bytes())?;
        w.write_all(&self.buf)?;
        w.flush()
    }
}

pub struct Reader {
    buf: Vec<u8>,
    pos: usize,
}

fn short() -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, "truncated frame")
}

/// The body of one frame; `Ok(None)` at a clean end of stream.
pub fn recv_frame(r: &mut impl Read) -> io::Result<Option<Vec<u8>>> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(e),
    }
    let mut buf = vec![0u8; u32::from_le_bytes(len) as usize];
    r.read_exact(&mut buf)?;
    Ok(Some(buf))
}

impl Reader {
    /// Reads one frame; `Ok(None)` at a clean end of stream.
    pub fn recv(r: &mut impl Read) -> io::Result<Option<Reader>> {
        Ok(recv_frame(r)?.map(Reader::new))
    }
    /// A reader over one frame's body.
    pub fn new(buf: Vec<u8>) -> Reader {
        Reader { buf, pos: 0 }
    }
    fn take(&mut self, n: usize) -> io::Result<&[u8]> {
        if self.pos + n > self.buf.len() {
            return Err(short());
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u8(&mut self) -> io::Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> io::Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    pub fn i64(&mut self) -> io::Result<i64> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn f64(&mut self) -> io::Result<f64> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn str(&mut self) -> io::Result<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8"))
    }
    pub fn strs(&mut self) -> io::Result<Vec<String>> {
        let n = self.u32()? as usize;
        (0..n).map(|_| self.str()).collect()
    }
    pub fn f64s(&mut self) -> io::Result<Vec<f64>> {
        let n = self.u32()? as usize;
        let b = self.take(8 * n)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
    pub fn i32s(&mut self) -> io::Result<Vec<i32>> {
        let n = self.u32()? as usize;
        let b = self.take(4 * n)?;
        Ok(b.chunks_exact(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
}
