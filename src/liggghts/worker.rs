//! The LIGGGHTS worker process (`grit-liggghts-worker`): loads libliggghts and liggghts-ext,
//! then serves [`protocol`](super::protocol) requests. Alone, it reads them from stdin and
//! answers on stdout; started by an MPI launcher (`backend.dem_ranks` > 1) with
//! `--connect SOCKET`, rank 0 talks to grit over that Unix socket and broadcasts every
//! request, so that all ranks make the same (collective) LIGGGHTS calls, and only rank 0
//! answers. LIGGGHTS's own output (screen) goes to stderr: the protocol has fd 1 to itself,
//! duplicated before anything is loaded. When LIGGGHTS calls exit(1) or MPI_Abort only the
//! worker dies; grit reports it.
use super::library::{extension_path, liggghts_path, Instance, Library};
use super::protocol::{op, recv_frame, Reader, Writer, ERR, OK};
use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::FromRawFd;
use std::os::unix::net::UnixStream;
use std::rc::Rc;

/// Rank 0's channel to grit.
struct Channel {
    from: Box<dyn Read>,
    to: io::BufWriter<Box<dyn Write>>,
}

fn channel(proto_fd: i32, socket: Option<&str>) -> io::Result<Channel> {
    Ok(match socket {
        Some(path) => {
            let s = UnixStream::connect(path)?;
            Channel {
                from: Box::new(io::BufReader::new(s.try_clone()?)),
                to: io::BufWriter::new(Box::new(s)),
            }
        }
        None => Channel {
            from: Box::new(io::stdin()),
            to: io::BufWriter::new(Box::new(unsafe { File::from_raw_fd(proto_fd) })),
        },
    })
}

/// This process's rank when the libraries could not be loaded (no MPI to ask): the
/// launchers' environment variables.
fn rank_from_env() -> usize {
    ["OMPI_COMM_WORLD_RANK", "PMI_RANK", "SLURM_PROCID"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
        .unwrap_or(0)
}

/// The next request on every rank: rank 0 reads it, the others get it broadcast.
/// `Ok(None)` when grit has gone (end of stream).
fn next_request(
    lib: &Library,
    size: usize,
    chan: Option<&mut Channel>,
) -> Result<Option<Vec<u8>>, String> {
    // a broken stream ends the worker as grit's going does (the other ranks are told)
    let mut frame = chan.and_then(|c| {
        recv_frame(&mut c.from).unwrap_or_else(|e| {
            eprintln!("grit-liggghts-worker: bad request stream: {e}");
            None
        })
    });
    if size > 1 {
        let mut len = frame.as_ref().map_or(-1, |f| f.len() as i64).to_le_bytes();
        lib.bcast(&mut len, true)?;
        let len = i64::from_le_bytes(len);
        if len < 0 {
            return Ok(None);
        }
        let buf = frame.get_or_insert_with(|| vec![0u8; len as usize]);
        lib.bcast(buf, false)?;
    }
    Ok(frame)
}

/// Entry point of the worker binary (`--connect SOCKET` under an MPI launcher). Returns the
/// process exit code.
pub fn main() -> i32 {
    // protocol channel = the original stdout; LIGGGHTS's printf/screen output -> stderr
    let proto_fd = unsafe { libc::dup(1) };
    if proto_fd < 0 || unsafe { libc::dup2(2, 1) } < 0 {
        eprintln!("grit-liggghts-worker: cannot set up its pipes");
        return 2;
    }
    let args: Vec<String> = std::env::args().collect();
    let socket = match args.get(1).map(String::as_str) {
        Some("--connect") if args.len() == 3 => Some(args[2].as_str()),
        None => None,
        _ => {
            eprintln!("grit-liggghts-worker is started by grit (usage: grit-liggghts-worker [--connect SOCKET])");
            return 2;
        }
    };
    let loaded = Library::load(&liggghts_path(), &extension_path()).and_then(|lib| {
        let (rank, size) = lib.mpi_init()?;
        Ok((Rc::new(lib), rank, size))
    });
    let (lib, rank, size) = match loaded {
        Ok(l) => l,
        Err(msg) => {
            // no MPI: rank 0 reports the failure to grit's first request, the others leave
            if rank_from_env() == 0 {
                if let Ok(mut c) = channel(proto_fd, socket) {
                    let _ = recv_frame(&mut c.from);
                    let _ = Writer::new(ERR).str(&msg).send(&mut c.to);
                }
            }
            eprintln!("grit-liggghts-worker: {msg}");
            return 3;
        }
    };
    let mut chan = if rank == 0 {
        match channel(proto_fd, socket) {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("grit-liggghts-worker: cannot reach grit: {e}");
                return 2;
            }
        }
    } else {
        None
    };
    let mut inst: Option<Instance> = None;
    let code = loop {
        let frame = match next_request(&lib, size, chan.as_mut()) {
            Ok(Some(f)) => f,
            Ok(None) => break 0,
            Err(e) => {
                eprintln!("grit-liggghts-worker: {e}");
                break 3;
            }
        };
        let reply = match handle(&mut Reader::new(frame), &lib, size, &mut inst) {
            Ok(Some(w)) => w,
            Ok(None) => {
                if let Some(c) = chan.as_mut() {
                    let _ = Writer::new(OK).send(&mut c.to);
                }
                break 0;
            }
            Err(msg) => Writer::new(ERR).str(&msg),
        };
        if let Some(c) = chan.as_mut() {
            if reply.send(&mut c.to).is_err() {
                break 0;
            }
        }
    };
    if let Some(i) = inst.take() {
        i.close();
    }
    lib.mpi_finalize();
    if let Some(c) = chan.as_mut() {
        let _ = c.to.flush();
    }
    code
}

fn io_err(e: io::Error) -> String {
    format!("malformed request: {e}")
}

fn need(inst: &Option<Instance>) -> Result<&Instance, String> {
    inst.as_ref()
        .ok_or_else(|| "LIGGGHTS is not open yet".to_string())
}

fn handle(
    req: &mut Reader,
    lib: &Rc<Library>,
    ranks: usize,
    inst: &mut Option<Instance>,
) -> Result<Option<Writer>, String> {
    let tag = req.u8().map_err(io_err)?;
    match tag {
        op::OPEN => {
            let args = req.strs().map_err(io_err)?;
            if inst.is_some() {
                return Err("LIGGGHTS is already open".into());
            }
            *inst = Some(Instance::open(lib.clone(), &args));
            Ok(Some(Writer::new(OK)))
        }
        op::COMMANDS => {
            let cmds = req.strs().map_err(io_err)?;
            let i = need(inst)?;
            for c in &cmds {
                i.command(c);
            }
            Ok(Some(Writer::new(OK)))
        }
        op::GATHER => {
            let a = need(inst)?.gather()?;
            Ok(Some(
                Writer::new(OK)
                    .i32s(&a.tag)
                    .f64s(&a.x)
                    .f64s(&a.v)
                    .f64s(&a.f)
                    .f64s(&a.omega)
                    .f64s(&a.radius)
                    .f64s(&a.rmass),
            ))
        }
        op::EXTERNAL_FORCES => {
            let fix = req.str().map_err(io_err)?;
            let tags = req.i32s().map_err(io_err)?;
            let f = req.f64s().map_err(io_err)?;
            let i = need(inst)?;
            if f.len() != 3 * tags.len() {
                return Err("external forces: 3 values per tag".into());
            }
            let cfix = std::ffi::CString::new(fix).unwrap();
            let rc = unsafe {
                i.lib.wcm.grit_wcm_set_external_forces(
                    i.handle,
                    cfix.as_ptr(),
                    tags.len() as i32,
                    tags.as_ptr(),
                    f.as_ptr(),
                )
            };
            if rc != 0 {
                return Err(i.last_ext_error());
            }
            Ok(Some(Writer::new(OK)))
        }
        op::CEMENT => {
            let walls = req.u8().map_err(io_err)?;
            let i = need(inst)?;
            unsafe { i.lib.wcm.grit_wcm_cement(i.handle, walls as i32) };
            Ok(Some(Writer::new(OK)))
        }
        op::COUNTS => {
            let len = req.i64().map_err(io_err)? as usize;
            let i = need(inst)?;
            let mut nb = vec![0i32; len];
            let mut nc = vec![0i32; len];
            let (mut tb, mut tc) = (0 as std::ffi::c_long, 0 as std::ffi::c_long);
            let rc = unsafe {
                i.lib.wcm.grit_wcm_counts(
                    i.handle,
                    len as i32,
                    nb.as_mut_ptr(),
                    nc.as_mut_ptr(),
                    &mut tb,
                    &mut tc,
                )
            };
            if rc != 0 {
                return Err(i.last_ext_error());
            }
            Ok(Some(Writer::new(OK).i32s(&nb).i32s(&nc).i64(tb).i64(tc)))
        }
        op::PAIR_STATE => {
            let ti = req.i64().map_err(io_err)? as i32;
            let tj = req.i64().map_err(io_err)? as i32;
            let i = need(inst)?;
            let mut a = 0.0;
            let s = unsafe { i.lib.wcm.grit_wcm_pair_state(i.handle, ti, tj, &mut a) };
            Ok(Some(Writer::new(OK).i64(s as i64).f64(a)))
        }
        op::SET_PAIR_STATES => {
            let ti = req.i32s().map_err(io_err)?;
            let tj = req.i32s().map_err(io_err)?;
            let states = req.i32s().map_err(io_err)?;
            let i = need(inst)?;
            if tj.len() != ti.len() || states.len() != ti.len() {
                return Err("pair states: one state per pair of tags".into());
            }
            let set = unsafe {
                i.lib.wcm.grit_wcm_set_pair_states(
                    i.handle,
                    ti.len() as i32,
                    ti.as_ptr(),
                    tj.as_ptr(),
                    states.as_ptr(),
                )
            };
            if set < 0 {
                return Err(i.last_ext_error());
            }
            Ok(Some(Writer::new(OK).i64(set)))
        }
        op::WALL_STATE => {
            let fix = req.str().map_err(io_err)?;
            let t = req.i64().map_err(io_err)? as i32;
            let i = need(inst)?;
            let mut a = 0.0;
            let mut xi = [0.0f64; 3];
            let cfix = std::ffi::CString::new(fix).unwrap();
            let s = unsafe {
                i.lib
                    .wcm
                    .grit_wcm_wall_state(i.handle, cfix.as_ptr(), t, &mut a, xi.as_mut_ptr())
            };
            Ok(Some(Writer::new(OK).i64(s as i64).f64(a).f64s(&xi)))
        }
        op::GLOBAL => {
            let name = req.str().map_err(io_err)?;
            let i = need(inst)?;
            let v = i
                .global(&name)
                .ok_or_else(|| format!("no LIGGGHTS global named {name}"))?;
            Ok(Some(Writer::new(OK).f64(v)))
        }
        op::TRACE => {
            let move_tag = req.i64().map_err(io_err)? as i32;
            let xs = req.f64s().map_err(io_err)?;
            let vs = req.f64s().map_err(io_err)?;
            let ws = req.f64s().map_err(io_err)?;
            let record = req.i32s().map_err(io_err)?;
            let wall_fix = req.str().map_err(io_err)?;
            if ranks > 1 {
                return Err(
                    "a prescribed-motion trace runs on one rank (backend.dem_ranks = 1)".into(),
                );
            }
            trace(need(inst)?, move_tag, [&xs, &vs, &ws], &record, &wall_fix).map(Some)
        }
        op::FIX_VECTOR => {
            let ids = req.strs().map_err(io_err)?;
            let idx = req.i32s().map_err(io_err)?;
            let i = need(inst)?;
            if ids.len() != idx.len() {
                return Err("fix vector: one index per fix id".into());
            }
            let mut out = Vec::with_capacity(ids.len());
            for (id, &k) in ids.iter().zip(&idx) {
                out.push(
                    i.fix_vector(id, k)
                        .ok_or_else(|| format!("no global vector element {} of fix {id}", k + 1))?,
                );
            }
            Ok(Some(Writer::new(OK).f64s(&out)))
        }
        op::MESH_Z => {
            let id = req.str().map_err(io_err)?;
            let i = need(inst)?;
            let c = std::ffi::CString::new(id).map_err(|e| e.to_string())?;
            let (mut lo, mut hi) = (0.0, 0.0);
            if unsafe {
                i.lib
                    .wcm
                    .grit_wcm_mesh_z_range(i.handle, c.as_ptr(), &mut lo, &mut hi)
            } != 0
            {
                return Err(i.last_ext_error());
            }
            Ok(Some(Writer::new(OK).f64(lo).f64(hi)))
        }
        op::MESH_STRESS => {
            let mode = req.u8().map_err(io_err)?;
            let i = need(inst)?;
            if unsafe { i.lib.wcm.grit_wcm_mesh_stress(i.handle, mode as i32) } != 0 {
                return Err(i.last_ext_error());
            }
            Ok(Some(Writer::new(OK)))
        }
        op::CLOSE => {
            if let Some(i) = inst.take() {
                i.close();
            }
            Ok(None)
        }
        other => Err(format!("unknown request {other}")),
    }
}

/// Prescribed motion of one atom, one LIGGGHTS step per entry: set x, v and ω of `move_tag`
/// (`xvw`: the three per-step arrays), `run 1 pre no post no`, record x, f and torque of the
/// `record` atoms and the contact state (pair state between record[0] and record[1], or the
/// state in wall fix `wall_fix`). One rank: the atoms are local.
fn trace(
    i: &Instance,
    move_tag: i32,
    xvw: [&[f64]; 3],
    record: &[i32],
    wall_fix: &str,
) -> Result<Writer, String> {
    let [xs, vs, ws] = xvw;
    if xs.len() != vs.len() || xs.len() != ws.len() || !xs.len().is_multiple_of(3) {
        return Err("trace: xs, vs and ws need 3 values per step".into());
    }
    let steps = xs.len() / 3;
    let mut fo = Vec::with_capacity(steps * 3 * record.len());
    let mut xo = Vec::with_capacity(steps * 3 * record.len());
    let mut to = Vec::with_capacity(steps * 3 * record.len());
    let mut st = Vec::with_capacity(steps);
    let cfix = std::ffi::CString::new(wall_fix).unwrap();
    for k in 0..steps {
        let m = i
            .local_index(move_tag)
            .ok_or_else(|| format!("trace: no atom with tag {move_tag}"))?;
        let at = |a: &[f64]| [a[3 * k], a[3 * k + 1], a[3 * k + 2]];
        i.put_xvw(m, at(xs), at(vs), at(ws));
        i.command("run 1 pre no post no");
        let a = i.gather()?;
        for &t in record {
            let j = a
                .tag
                .iter()
                .position(|&x| x == t)
                .ok_or_else(|| format!("trace: no atom with tag {t}"))?;
            fo.extend_from_slice(&a.f[3 * j..3 * j + 3]);
            xo.extend_from_slice(&a.x[3 * j..3 * j + 3]);
            let l = i
                .local_index(t)
                .ok_or_else(|| format!("trace: no local atom with tag {t}"))?;
            to.extend_from_slice(&i.torque(l));
        }
        let s = unsafe {
            if !wall_fix.is_empty() {
                i.lib.wcm.grit_wcm_wall_state(
                    i.handle,
                    cfix.as_ptr(),
                    record[0],
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                )
            } else if record.len() >= 2 {
                i.lib
                    .wcm
                    .grit_wcm_pair_state(i.handle, record[0], record[1], std::ptr::null_mut())
            } else {
                -1
            }
        };
        st.push(s);
    }
    Ok(Writer::new(OK).f64s(&fo).f64s(&xo).f64s(&to).i32s(&st))
}
