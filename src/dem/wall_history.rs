//! The particle-wall contact histories of the native kernel: N_SLOTS for each particle near a
//! wall (the near-wall list of src/dem/native.rs; every other particle's wall contacts are
//! open), stored together in particle order, and one byte per particle whose bit `slot` says
//! that slot's contact is not open. The gather reads the bytes (100 kB for 1e5 grains) and
//! touches a history only where its contact is, or is becoming, closed. Stored for every
//! particle (48 B x N_SLOTS each, 34 MB for 1e5 grains), the histories were far out of cache,
//! and reading each near-wall grain's at every step cost a tenth of a full-scale produce step
//! (perf on Set I). Checkpoints and samples hold every particle's N_SLOTS histories, as before.
use super::contact::{ContactHistory, ContactState};
use super::walls::N_SLOTS;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(from = "Vec<ContactHistory>", into = "Vec<ContactHistory>")]
pub(super) struct WallHistories {
    /// Per particle, its entry in `hist`, or `NONE`: a particle without one has every wall
    /// contact open. The near-wall particles have one ([`WallHistories::keep`]), in particle
    /// order while `ordered`.
    entry: Vec<u32>,
    /// N_SLOTS histories per entry.
    hist: Vec<ContactHistory>,
    /// Per particle, bit `slot` set iff its history of `slot` is not open.
    closed: Vec<u8>,
    ordered: bool,
}

const NONE: u32 = u32::MAX;

/// The wall histories of a block of consecutive particles.
pub(super) struct WallBlock<'a> {
    /// The histories of the block's particles that have an entry, N_SLOTS each, in order.
    hist: &'a mut [ContactHistory],
    closed: &'a mut [u8],
    entry: &'a [u32],
}

impl<'a> WallBlock<'a> {
    /// Per particle of the block: its histories (if it has an entry: it is near a wall) and
    /// its closed bits.
    pub fn particles(self) -> impl Iterator<Item = (Option<&'a mut [ContactHistory]>, &'a mut u8)> {
        let mut hist = self.hist.chunks_mut(N_SLOTS);
        self.entry
            .iter()
            .zip(self.closed.iter_mut())
            .map(move |(&e, c)| ((e != NONE).then(|| hist.next()).flatten(), c))
    }
}

const _: () = assert!(N_SLOTS <= 8, "one bit per wall slot in a byte");

fn closed_bits(h: &[ContactHistory]) -> u8 {
    h.iter()
        .enumerate()
        .filter(|(_, h)| h.state != ContactState::Open)
        .fold(0, |b, (s, _)| b | 1 << s)
}

impl From<Vec<ContactHistory>> for WallHistories {
    /// From every particle's N_SLOTS histories: an entry for each with a closed one.
    fn from(all: Vec<ContactHistory>) -> Self {
        let closed: Vec<u8> = all.chunks(N_SLOTS).map(closed_bits).collect();
        let mut w = WallHistories {
            entry: vec![NONE; closed.len()],
            hist: Vec::new(),
            closed,
            ordered: true,
        };
        for (i, h) in all.chunks(N_SLOTS).enumerate() {
            if w.closed[i] != 0 {
                w.entry[i] = (w.hist.len() / N_SLOTS) as u32;
                w.hist.extend_from_slice(h);
            }
        }
        w
    }
}

impl From<WallHistories> for Vec<ContactHistory> {
    fn from(w: WallHistories) -> Self {
        (0..w.entry.len()).flat_map(|i| w.of(i)).collect()
    }
}

impl WallHistories {
    /// `n` particles, every contact open.
    pub fn new(n: usize) -> Self {
        WallHistories {
            entry: vec![NONE; n],
            hist: Vec::new(),
            closed: vec![0; n],
            ordered: true,
        }
    }

    /// The histories of particle `i`.
    pub fn of(&self, i: usize) -> [ContactHistory; N_SLOTS] {
        match self.entry[i] {
            NONE => [ContactHistory::default(); N_SLOTS],
            e => {
                let e = e as usize * N_SLOTS;
                self.hist[e..e + N_SLOTS].try_into().unwrap()
            }
        }
    }

    /// Entries for the particles flagged in `near`, in particle order, with the histories
    /// they had; every other particle's contacts are opened.
    pub fn keep(&mut self, near: &[bool]) {
        let mut hist = Vec::with_capacity(near.iter().filter(|&&n| n).count() * N_SLOTS);
        for (i, &near) in near.iter().enumerate() {
            if near {
                let h = self.of(i);
                self.entry[i] = (hist.len() / N_SLOTS) as u32;
                hist.extend_from_slice(&h);
            } else {
                self.entry[i] = NONE;
                self.closed[i] = 0;
            }
        }
        self.hist = hist;
        self.ordered = true;
    }

    /// The gather's blocks of `block` particles: each block's histories (its entries, in
    /// particle order), its particles' closed bits and entries (`NONE`: no entry).
    pub fn blocks_mut(&mut self, block: usize) -> Vec<WallBlock<'_>> {
        if !self.ordered {
            let had: Vec<bool> = self.entry.iter().map(|&e| e != NONE).collect();
            self.keep(&had);
        }
        let mut rest = self.hist.as_mut_slice();
        let mut out = Vec::with_capacity(self.entry.len().div_ceil(block));
        for (entry, closed) in self.entry.chunks(block).zip(self.closed.chunks_mut(block)) {
            let n = entry.iter().filter(|&&e| e != NONE).count() * N_SLOTS;
            let (hist, r) = std::mem::take(&mut rest).split_at_mut(n);
            rest = r;
            out.push(WallBlock {
                hist,
                closed,
                entry,
            });
        }
        out
    }

    /// Open the contacts of the slots in `slots` on every particle (the wall is gone or
    /// changed shape).
    pub fn open_slots(&mut self, slots: std::ops::Range<usize>) {
        let mask = slots.clone().fold(0u8, |b, s| b | 1 << s);
        for (&e, c) in self.entry.iter().zip(&mut self.closed) {
            if *c & mask != 0 {
                let e = e as usize * N_SLOTS;
                self.hist[e + slots.start..e + slots.end].fill(ContactHistory::default());
                *c &= !mask;
            }
        }
    }

    /// Particle k of the result is particle `order[k]` of before.
    pub fn permute(&mut self, order: &[usize]) {
        self.entry = order.iter().map(|&i| self.entry[i]).collect();
        self.closed = order.iter().map(|&i| self.closed[i]).collect();
        self.ordered = false;
    }

    /// These particles followed by `other`'s.
    pub fn extend(&mut self, other: &WallHistories) {
        let base = (self.hist.len() / N_SLOTS) as u32;
        self.entry.extend(other.entry.iter().map(|&e| match e {
            NONE => NONE,
            e => e + base,
        }));
        self.hist.extend_from_slice(&other.hist);
        self.closed.extend_from_slice(&other.closed);
        self.ordered &= other.ordered;
    }

    /// `f` on every history (cementation; `f` must leave an open contact open).
    pub fn for_each_mut(&mut self, f: impl Fn(&mut ContactHistory)) {
        self.hist.iter_mut().for_each(f);
        for (&e, c) in self.entry.iter().zip(&mut self.closed) {
            if e != NONE {
                let e = e as usize * N_SLOTS;
                *c = closed_bits(&self.hist[e..e + N_SLOTS]);
            }
        }
    }

    pub fn bytes(&self) -> usize {
        self.hist.len() * std::mem::size_of::<ContactHistory>() + self.entry.len() * 5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(state: ContactState) -> ContactHistory {
        ContactHistory {
            state,
            sqrt_a: 1.0,
            ..Default::default()
        }
    }

    /// The bits and entries follow the histories through every change, the blocks hand out
    /// each particle's own histories, and the stored form is every particle's N_SLOTS
    /// histories (the format of checkpoints before the entries).
    #[test]
    fn the_entries_and_bits_follow_the_histories() {
        let mut all = vec![ContactHistory::default(); 4 * N_SLOTS];
        all[1] = closed(ContactState::Bond);
        all[N_SLOTS + 4] = closed(ContactState::Hertz);
        all[3 * N_SLOTS + 1] = closed(ContactState::Adhesive);
        all[3 * N_SLOTS + 6] = closed(ContactState::Hertz);
        let mut w = WallHistories::from(all.clone());
        assert_eq!(w.closed, vec![0b10, 0b1_0000, 0, 0b100_0010]);
        assert_eq!(w.hist.len(), 3 * N_SLOTS);
        assert_eq!(
            bincode::serialize(&w).unwrap(),
            bincode::serialize(&all).unwrap()
        );
        w.permute(&[3, 0, 2, 1]);
        assert_eq!(w.closed, vec![0b100_0010, 0b10, 0, 0b1_0000]);
        assert_eq!(w.of(0)[6].state, ContactState::Hertz);
        // Blocks of two: the first block's histories are particle 0's then 1's.
        let got: Vec<Option<u8>> = w
            .blocks_mut(2)
            .into_iter()
            .flat_map(|b| b.particles())
            .map(|(h, _)| h.map(|h| h.iter().map(|h| h.state as u8).max().unwrap()))
            .collect();
        use ContactState::*;
        let code = |s: ContactState| Some(s as u8);
        assert_eq!(got, vec![code(Hertz), code(Bond), None, code(Hertz)]);
        // Particle 0 stays near; 1 leaves (its bond is opened); 2 comes near.
        w.keep(&[true, false, true, true]);
        assert_eq!(w.closed, vec![0b100_0010, 0, 0, 0b1_0000]);
        assert!(w.of(1).iter().all(|h| *h == ContactHistory::default()));
        assert!(w.of(2).iter().all(|h| *h == ContactHistory::default()));
        assert_eq!(w.of(3)[4].state, ContactState::Hertz);
        w.open_slots(4..7);
        assert_eq!(w.closed, vec![0b10, 0, 0, 0]);
        assert_eq!(w.of(0)[6], ContactHistory::default());
        w.for_each_mut(|h| h.state = ContactState::Hertz);
        assert_eq!(w.closed, vec![0b111_1111, 0, 0b111_1111, 0b111_1111]);
        let back: WallHistories = bincode::deserialize(&bincode::serialize(&w).unwrap()).unwrap();
        assert_eq!(back.closed, w.closed);
        assert_eq!(
            Vec::<ContactHistory>::from(back),
            Vec::<ContactHistory>::from(w)
        );
    }
}
