//! What a frame computes from the voxels alone, whatever the view, kept for
//! the frames of a static volume.

use super::*;

/// The view-independent structures of a frame, made once per volume: the
/// x/y-transposed copy (read by views whose major axis is x; 8-bit when
/// every voxel fits, as a frame makes it) with the largest voxel of each of
/// its beams, and the largest voxel of each row along x (the beam maxima of
/// the other views). [`Pipeline::render_prepared`] reads them instead of
/// making them, so a static volume's frames skip the `transpose` and
/// `beams` stages; every frame of a dynamic volume makes what it needs
/// itself (a frame transposes only the columns it may fetch). Memory: one
/// more copy of the volume (8-bit for 8-bit data) and `2·(nx + ny)·nz`
/// bytes of maxima.
#[derive(Debug, PartialEq, Eq)]
pub struct Prepared {
    dims: [usize; 3],
    bits: u32,
    pub(super) xy: Option<(Transposed, Vec<u16>)>,
    pub(super) rows: Vec<u16>,
}

impl Prepared {
    /// Make them for `vol` (transposing at the instruction-set level `isa`;
    /// every level gives the same bits).
    pub fn new(vol: &Volume, isa: Isa) -> Prepared {
        let [nx, _, _] = vol.dims;
        let xy = (nx > 1).then(|| {
            let mut beams = Vec::new();
            if vol.bits <= 8 {
                let mut t = Vec::<u8>::new();
                transpose_xy(isa, vol, &mut t, &mut beams, None, 0);
                if beams.iter().all(|&m| m <= u8::MAX as u16) {
                    return (Transposed::Narrow(t), beams);
                }
            }
            let mut t = Vec::<u16>::new();
            transpose_xy(isa, vol, &mut t, &mut beams, None, 0);
            (Transposed::Wide(t), beams)
        });
        let mut rows = Vec::new();
        row_beams(Voxels::of(vol), nx.max(1), &mut rows);
        Prepared {
            dims: vol.dims,
            bits: vol.bits,
            xy,
            rows,
        }
    }

    /// Whether these were made from a volume of `vol`'s dimensions and bits.
    pub fn fits(&self, vol: &Volume) -> bool {
        self.dims == vol.dims
            && self.bits == vol.bits
            && self.rows.len() * self.dims[0] == vol.data.len()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        let copy = match &self.xy {
            Some((Transposed::Wide(t), b)) => 2 * (t.len() + b.len()),
            Some((Transposed::Narrow(t), b)) => t.len() + 2 * b.len(),
            None => 0,
        };
        copy + 2 * self.rows.len()
    }
}
