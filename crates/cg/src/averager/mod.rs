//! The averager: kernels, probes, a boundary treatment and a field list configure it; frames
//! stream through it; a [`FieldTable`] comes out (docs/method.md §3, §5–§7, §9).
//!
//! One averaging run flows through the stages below, each a file with one job; calls go down
//! the list, never up or sideways, and every stage reads the options and needs of 1 and 2:
//! 1. `options.rs`: [`AveragerOptions`], the fluctuation reference and the [`Traversal`];
//! 2. `needs.rs`: which sums, passes and items the requested fields need, decided once in
//!    [`Averager::new`];
//! 3. `run.rs`: [`Averager::run`], the output times in order over the streaming time window
//!    (a reader thread reads ahead when parallel); per time the window's weights w_k, then
//!    one traversal gives one row per probe;
//! 4. `prepare.rs`: each frame once, as it enters the window ([`Averager::prepare`]): cell
//!    lists, periodic ghosts and mirror images, branch vectors with their unit vectors and
//!    lengths, contact and wall torques and powers;
//! 5. one traversal, chosen in [`Averager::new`] from the [`Traversal`], for the two passes:
//!    pass 1 the densities ρ, ρu, ρι, ρι·ω, ρE, ρU, ρη (with mirror images when asked),
//!    giving u and ω; pass 2 the fluctuations v′ = v_i − u, ω′ = ω_i − ω (at the probe, or
//!    with [`Fluctuation::AtParticle`] against u and ω at each particle), the pair-contact
//!    sums T_c, M_c, M′, q_E, Γ and the wall sums T_b, M_b (or Weinhart's T_w, t); and, when
//!    asked, the balance residuals from exact kernel derivatives:
//!    - `scatter.rs`, item-major (the default for point probes): each item visits the samples
//!      in its reach, with its geometry set up once; `candidates.rs` gathers the samples near
//!      a contact segment before their weights are computed in one batch;
//!    - `gather.rs`, probe-major (footprints, or on request): each sample searches its items;
//!      it also gives the fields at the particles that [`Fluctuation::AtParticle`] needs;
//! 6. `terms.rs`: what one particle, contact or wall contact adds to one sample, shared by
//!    both traversals;
//! 7. [`crate::field::sums`]: the arithmetic on the sums (scaling, rotation into the probe
//!    basis, their combination into fields) and the row of field values of a probe; the
//!    item-major traversal keeps its pass-2 sums by slot in `field/slots.rs`, one array
//!    per sum the fields need (the layout from `needs.rs`).
//!
//! Conventions, throughout: a sample's sums are Cartesian, rotated once into its probe's
//! basis; the serial and parallel paths of either traversal run the same arithmetic in the
//! same order and agree bit for bit; the two traversals agree with each other to round-off
//! (only the order of the sums differs; tested in `tests/walls.rs`).

use crate::error::CgError;
use crate::field::{Field, FieldTable};
use crate::kernel::{MercuryCgWeight, SpaceKernel, TimeKernel};
use crate::probe::ProbeSet;
use grainfield_core::{Frame, Vec3};

mod candidates;
mod gather;
mod needs;
mod options;
mod prepare;
mod run;
mod scatter;
mod terms;

pub use options::{AveragerOptions, ContactWeight, Fluctuation, Traversal};
pub use prepare::{FrameGrids, PreparedFrame, WALL_CONTACT_TOLERANCE};
pub use run::{Progress, RunError, READ_AHEAD};

/// The Zhu–Yu averager.
#[derive(Clone, Debug)]
pub struct Averager {
    space: SpaceKernel,
    time: TimeKernel,
    probes: ProbeSet,
    options: AveragerOptions,
    needs: needs::Needs,
    /// Bounding box of every probe's reach (rays are clipped to it).
    domain: (Vec3, Vec3),
    /// The binned samples of the item-major traversal (point probes, unless probe-major is asked).
    samples: Option<scatter::SampleIndex>,
    /// MercuryCG's contact weight, when [`ContactWeight::MercuryCg`] is asked.
    mercury: Option<MercuryCgWeight>,
}

/// MercuryCG's contact weight for `space`, or why it cannot be used here.
fn mercury_weight(space: &SpaceKernel, needs: &needs::Needs, item_major: bool) -> Result<MercuryCgWeight, CgError> {
    let SpaceKernel::Gaussian(g) = space else {
        return Err(CgError::Probes(
            "contact_weight = \"mercury-cg\" is MercuryCG's weight for its Gaussian kernel; choose \
             kernel = { type = \"gaussian\", w = ... }"
                .into(),
        ));
    };
    if needs.balance {
        return Err(CgError::Probes(
            "balance residuals hold for the kernel's own contact weight, not for contact_weight = \"mercury-cg\" \
             (drop res_mass, res_mom and res_ang, or the option)"
                .into(),
        ));
    }
    if !item_major {
        return Err(CgError::Probes(
            "contact_weight = \"mercury-cg\" needs point probes visited item-major (a grid with n > 1 on every \
             axis, points or cylindrical rings, and the default traversal)"
                .into(),
        ));
    }
    Ok(MercuryCgWeight::new(g.w()))
}

/// Why `options` cannot give a partial average (docs/method.md §13), if they ask for one:
/// an empty species list; images for every field; a field whose contact terms need both
/// particles of a contact (torques, powers or the end-point weights of M′ and Γ).
fn check_partial(options: &AveragerOptions, needs: &needs::Needs) -> Result<(), CgError> {
    let Some(species) = &options.species else {
        return Ok(());
    };
    if species.is_empty() {
        return Err(CgError::Probes(
            "[averaging] species is empty: list the species to average, or drop the key to average every particle"
                .into(),
        ));
    }
    let b = &options.boundary;
    if b.images == crate::boundary::ImageScope::All && b.mirror != crate::boundary::MirrorMode::Off {
        return Err(CgError::Probes(
            "[averaging] species with boundary.images = \"all\" is not supported (the image frame would mirror \
             contact ends); use images = \"densities\" or no mirror"
                .into(),
        ));
    }
    if needs.needs_both_ends() {
        let field = options
            .fields
            .iter()
            .find(|f| needs::Needs::of(&[**f], b.treatment).needs_both_ends())
            .map_or("?", |f| f.name());
        return Err(CgError::Probes(format!(
            "field '{field}' is not defined for a partial average ([averaging] species): its contact terms \
             (torques, powers, end-point weights) need both particles of a contact; partial averages give \
             densities, velocities, the stresses T, T_kin, T_c, T_b and the fields derived from them"
        )));
    }
    Ok(())
}

impl Averager {
    /// An averager of the given kernels over the given probes.
    pub fn new(
        space: SpaceKernel,
        time: TimeKernel,
        probes: ProbeSet,
        options: AveragerOptions,
    ) -> Result<Self, CgError> {
        if options.fields.is_empty() {
            return Err(CgError::Probes("no fields requested".into()));
        }
        if let Some(rho_p) = options.particle_density {
            if !(rho_p.is_finite() && rho_p > 0.0) {
                return Err(CgError::Probes(format!(
                    "particle density must be positive, got {rho_p}"
                )));
            }
        }
        let needs = needs::Needs::of(&options.fields, options.boundary.treatment);
        needs.check(&probes)?;
        check_partial(&options, &needs)?;
        let domain = prepare::probe_domain(&probes, &space);
        let samples = if options.traversal.item_major(&probes) {
            scatter::SampleIndex::new(&probes, space.support_radius(), options.parallel)
        } else {
            None
        };
        let mercury = match options.contact_weight {
            ContactWeight::Kernel => None,
            ContactWeight::MercuryCg => Some(mercury_weight(&space, &needs, samples.is_some())?),
        };
        Ok(Averager {
            space,
            time,
            probes,
            options,
            needs,
            domain,
            samples,
            mercury,
        })
    }

    /// The same averager over a subset of its probes (`probes`, from [`ProbeSet::select`]),
    /// for a distributed run: each probe of the subset gets the rows of the whole set bit for
    /// bit when its frames are prepared on the whole frames' grids
    /// ([`Averager::prepare_on_grids`]). It keeps the whole set's domain (wall rays are
    /// clipped to it) and the whole set's ray and image reach.
    pub fn with_probes(&self, probes: ProbeSet) -> Result<Self, CgError> {
        if !probes.footprint().same_as(self.probes.footprint()) || probes.components() != self.probes.components() {
            return Err(CgError::Probes(
                "a subset of probes must keep the footprint and components of the whole set".into(),
            ));
        }
        self.needs.check(&probes)?;
        let samples = if self.options.traversal.item_major(&probes) {
            scatter::SampleIndex::new(&probes, self.space.support_radius(), self.options.parallel)
        } else {
            None
        };
        if self.mercury.is_some() && samples.is_none() {
            return Err(CgError::Probes(
                "contact_weight = \"mercury-cg\" needs point probes visited item-major".into(),
            ));
        }
        Ok(Averager {
            space: self.space.clone(),
            time: self.time.clone(),
            probes,
            options: self.options.clone(),
            needs: self.needs,
            domain: self.domain,
            samples,
            mercury: self.mercury,
        })
    }

    /// The bounding box of every probe's reach (the wall rays are clipped to it).
    pub fn domain(&self) -> (Vec3, Vec3) {
        self.domain
    }

    /// [`Averager::prepare`] with the cell lists on the grids of the whole frame this frame is
    /// a part of (every particle, contact and wall contact of `part` is one of the whole
    /// frame's, in the same relative order).
    pub fn prepare_on_grids(&self, part: Frame, grids: &FrameGrids) -> Result<PreparedFrame, CgError> {
        self.prepare_frame_on(part, Some(grids))
    }

    /// The space kernel.
    pub fn space_kernel(&self) -> &SpaceKernel {
        &self.space
    }

    /// The time kernel.
    pub fn time_kernel(&self) -> &TimeKernel {
        &self.time
    }

    /// The probes.
    pub fn probes(&self) -> &ProbeSet {
        &self.probes
    }

    /// The options.
    pub fn options(&self) -> &AveragerOptions {
        &self.options
    }

    /// Builds entries (periodic ghosts, mirror images), cell lists and derived contact data of a
    /// frame; checks that the frame has what the fields need.
    pub fn prepare(&self, frame: Frame) -> Result<PreparedFrame, CgError> {
        self.prepare_frame(frame)
    }

    /// The material density ρ_p used for φ (an error when the particles' densities differ:
    /// φ then takes each particle's own volume).
    pub fn particle_density(&self, frame: &Frame) -> Result<f64, CgError> {
        self.frame_particle_density(frame)
    }

    /// Averages one window of prepared frames (any order) for output time `t` and returns
    /// one row of field values per probe (without the time and coordinate columns).
    pub fn average_window(
        &self,
        frames: &[&PreparedFrame],
        t: f64,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<Vec<f64>>, CgError> {
        self.average_window_with(frames, t, None, &|_| Vec::new(), progress)
    }

    /// Streams `source` through the averager for every output time in `times` (sorted
    /// ascending here) and returns the table. Only the frames inside the current window are
    /// held in memory, plus, when the options ask for parallel work, up to [`READ_AHEAD`] + 1
    /// frames that a reader thread has already taken from `source` (so a parallel run may
    /// read up to that many frames past the last window; a serial one stops at the first
    /// frame beyond it).
    pub fn run<E: Send>(
        &self,
        source: impl Iterator<Item = Result<Frame, E>> + Send,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        self.run_stream(source.map(|item| item.map(|f| (f, None))), times, progress)
    }

    /// [`Averager::run`] over parts of frames, each prepared on the grids of its whole frame
    /// ([`Averager::prepare_on_grids`]): a distributed run, where this averager holds a subset
    /// of the probes ([`Averager::with_probes`]) and each frame only the items they reach.
    pub fn run_on_grids<E: Send>(
        &self,
        source: impl Iterator<Item = Result<(Frame, FrameGrids), E>> + Send,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        self.run_stream(source.map(|item| item.map(|(f, g)| (f, Some(g)))), times, progress)
    }

    /// Column names and the first column of each field.
    pub fn columns(&self) -> (Vec<String>, Vec<(Field, usize)>) {
        self.table_columns()
    }
}
