//! On-target example of `dualrub-core`: one condensed Newton solve of the
//! rub-impact dual rotor at ω1 = 1065 rad/s (in contact), in f64 and in f32,
//! then envelope checks of measured-style points (the solved amplitudes and
//! a fixed list) against a host-computed envelope file embedded with
//! `include_bytes!`, on a Cortex-M7 (QEMU `mps2-an500`), printing
//! machine-readable lines over semihosting and exiting with status 0 on
//! success, ≠ 0 on any error.
//!
//! Output (one `key value` pair per line; `ci.sh` saves it for comparison
//! with host values):
//!
//! ```text
//! omega1 1065
//! r_h_f64 <{:e}, shortest round-trip>   r_l_f64 …   iterations_f64 …
//! residual_f64 …   step_f64 …   contact_f64 …   stack_f64 <bytes>
//! r_h_f32 …        r_l_f32 …    iterations_f32 …  …   stack_f32 <bytes>
//! envelope_bytes …  envelope_crc …
//! measure_<i> record=<name> samples=… fs=… omega1=… omega2=… r_l=<e> r_h=<e>
//!             indicator=<e> indicator_raw=<e> spectrum=<rub|healthy>
//! stack_measure <bytes>   stack_env_load …  stack_env_check …
//! verdict_<i> source=<point|record> rotor=hp omega=<e> amp=<e> rub=<verdict> rub_above=<e> rub_below=<e>
//!             healthy=<verdict> healthy_above=<e> healthy_below=<e> condition=<condition>
//!             [records: indicator=<e> spectrum=<verdict> spectrum_above=<e> spectrum_below=<e> diagnosis=<diagnosis>]
//! clearance_grid_points …  clearance_grid_healthy_above_delta 0
//! status ok
//! ```
//!
//! The `measure_<i>` lines come from the stored probe records
//! (`data/probe-W.bin`, host-written): the core's streaming `measure` on
//! 1024 samples each. (`verdict_<i>` and `measure_<i>` are one line each.) Verdicts and conditions are the codes of
//! `dualrub_core::envelope::{Verdict, Condition}`; `*_above`/`*_below` are
//! `Verdict::distances` in metres: exactly what
//! `dualrub envelope check data/envelope.bin --omega W --amp R --rotor X --json`
//! prints as `rub.above`, `rub.below`, … on the host.
//!
//! No allocation: `dualrub-core` is linked without `std` and this crate has
//! no global allocator, so any `alloc`/`std` use that creeps into the core
//! breaks this build. The workspaces live in one static (`.bss`), never on
//! the stack; the stack used by each `solve` call is measured by painting.
//!
//! With `--features baseline` the solves and the envelope checks are
//! skipped (same runtime, printing and painting) so that `size-report.sh`
//! can attribute flash and RAM to the core; with `--features no-envelope`
//! only the envelope checks are (`build.rs` sets `cfg(envelope)` unless one
//! of the two is on), which gives the envelope's share.

#![no_std]
#![no_main]

use core::arch::asm;
#[cfg(not(feature = "baseline"))]
use core::mem::MaybeUninit;
use core::mem::{size_of, ManuallyDrop};
use core::ptr;

use cortex_m_rt::{entry, exception, ExceptionFrame};
#[cfg(envelope)]
use cortex_m_semihosting::hprint;
use cortex_m_semihosting::{debug, hprintln};

#[cfg(envelope)]
use dualrub_core::envelope::{
    self as env, Band, BandId, Condition, Diagnosis, EnvelopeFile, FormatError, Kind, Rotor,
    Verdict,
};
#[cfg(envelope)]
use dualrub_core::measure::{
    record::{measure_record, ProbeRecord},
    Measure, Summary,
};
#[cfg(envelope)]
use dualrub_core::Nh5;
use dualrub_core::RotorModel;
#[cfg(not(feature = "baseline"))]
use dualrub_core::{solve, Guess, NewtonOptions};
use dualrub_core::{Error, Solution, Workspace32, Workspace64};

/// The contact speed of the check [rad/s].
const OMEGA1: f64 = 1065.0;

/// Clearance δ of the reference rotor \[m\]: the HP healthy band is clipped
/// there.
#[cfg(envelope)]
const DELTA: f64 = dualrub_core::RotorParams::REFERENCE.delta;

// ---------------------------------------------------------------------------
// Workspaces
// ---------------------------------------------------------------------------

/// The two workspaces are used one after the other, so they share one
/// static: static RAM is max(f64, f32) instead of the sum. Both `new()` are
/// all-zero `const fn`s, so the static goes to `.bss`.
union Arena {
    f64: ManuallyDrop<Workspace64>,
    f32: ManuallyDrop<Workspace32>,
    /// The envelope bands, loaded after the solves (see `EnvStore`).
    #[cfg(envelope)]
    env: ManuallyDrop<EnvStore>,
    /// The streaming `measure` state, used after the solves and before the
    /// envelope is loaded.
    #[cfg(envelope)]
    meas: ManuallyDrop<Measure<Nh5>>,
}

// ---------------------------------------------------------------------------
// Stack painting
// ---------------------------------------------------------------------------

/// Paint pattern of the unused stack.
const PAINT: u32 = 0xC0FF_EE55;
/// Stack kept unpainted below the caller's SP (covers `paint`'s own frame).
const MARGIN: usize = 256;

extern "C" {
    /// Lowest address the stack may reach: end of `.bss`/`.uninit`
    /// (cortex-m-rt 0.7 `link.x`; equals `__sheap`, no heap here).
    static _stack_end: u32;
    /// Initial SP, top of RAM (cortex-m-rt 0.7 `link.x`).
    static _stack_start: u32;
}

#[inline(always)]
fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer; no memory access.
    unsafe { asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
    sp
}

fn stack_bottom() -> usize {
    // Only the address of the linker symbol is taken (no unsafe needed).
    ptr::addr_of!(_stack_end) as usize
}

fn stack_top() -> usize {
    // Only the address of the linker symbol is taken (no unsafe needed).
    ptr::addr_of!(_stack_start) as usize
}

/// Fills `[bottom, top)` (word aligned, below the live stack) with `PAINT`.
#[inline(never)]
fn paint(bottom: usize, top: usize) {
    let mut p = bottom;
    while p < top {
        // SAFETY: `[bottom, top)` is RAM between the end of `.bss` and the
        // current SP minus `MARGIN`: no live object is there.
        unsafe { ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Lowest address in `[bottom, top)` whose word is no longer `PAINT`
/// (`top` if none).
#[inline(never)]
fn lowest_dirty(bottom: usize, top: usize) -> usize {
    let mut p = bottom;
    while p < top {
        // SAFETY: see `paint`.
        if unsafe { ptr::read_volatile(p as *const u32) } != PAINT {
            return p;
        }
        p += 4;
    }
    top
}

/// Peak stack of one call.
struct StackUse {
    /// Bytes below the SP at the call site: the stack of the call itself.
    bytes: usize,
    /// Bytes already in use at the call site (reset, `main`, `run`), so the
    /// program's peak is `caller + bytes`.
    caller: usize,
    /// The painted region was exhausted (the stack reached `.bss`).
    overflow: bool,
}

/// Runs `f` (which must be an `#[inline(never)]` function so that its
/// frames are all below our SP) and measures how deep it went.
#[inline(always)]
fn measure<R>(f: impl FnOnce() -> R) -> (R, StackUse) {
    let bottom = (stack_bottom() + 3) & !3;
    let top = (sp() - MARGIN) & !3;
    paint(bottom, top);
    let base = sp();
    let r = f();
    let low = lowest_dirty(bottom, top);
    let overflow = low == bottom;
    (
        r,
        StackUse {
            bytes: base - low,
            caller: stack_top() - base,
            overflow,
        },
    )
}

// ---------------------------------------------------------------------------
// The solves
// ---------------------------------------------------------------------------

/// What a solve reads besides its workspace: the rotor model. The
/// baseline build has none, so that it contains no core code at all.
#[cfg(not(feature = "baseline"))]
type Model = RotorModel;
#[cfg(feature = "baseline")]
type Model = ();

/// The f64 solve: `Workspace64` (exact sparse DFT), f64 Newton tolerances.
/// `#[inline(never)]` so that all of `solve`'s frames are below the SP at
/// which `measure` painted.
#[cfg(not(feature = "baseline"))]
#[inline(never)]
fn solve64(model: &Model, ws: &mut Workspace64) -> Result<Solution, Error> {
    solve(
        model,
        ws,
        OMEGA1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
}

/// The f32 solve: `Workspace32` (microfft AFT), f32 Newton tolerances.
#[cfg(not(feature = "baseline"))]
#[inline(never)]
fn solve32(model: &Model, ws: &mut Workspace32) -> Result<Solution, Error> {
    solve(
        model,
        ws,
        OMEGA1,
        Guess::Linear,
        &NewtonOptions::default_for::<f32>(),
    )
}

/// Baseline build: an opaque result instead of the core, so that the
/// printing of both outcomes stays in the binary.
#[cfg(feature = "baseline")]
#[inline(never)]
fn solve64(_: &Model, _: &mut Workspace64) -> Result<Solution, Error> {
    core::hint::black_box(Err(Error::SingularJacobian { iteration: 0 }))
}

#[cfg(feature = "baseline")]
#[inline(never)]
fn solve32(_: &Model, _: &mut Workspace32) -> Result<Solution, Error> {
    core::hint::black_box(Err(Error::SingularJacobian { iteration: 0 }))
}

/// Builds the model into its static; out of line so that the by-value
/// temporary of `reference()` is not part of `main`'s frame during the solves.
#[cfg(not(feature = "baseline"))]
#[inline(never)]
fn init_model(slot: &'static mut MaybeUninit<RotorModel>) -> &'static RotorModel {
    slot.write(RotorModel::reference())
}

fn report(tag: &str, sol: &Solution, stack: &StackUse) {
    hprintln!("r_h_{} {:e}", tag, sol.r_h);
    hprintln!("r_l_{} {:e}", tag, sol.r_l);
    hprintln!("iterations_{} {}", tag, sol.newton.iterations);
    hprintln!("residual_{} {:e}", tag, sol.newton.residual_norm);
    hprintln!("step_{} {:e}", tag, sol.newton.step_norm);
    hprintln!("contact_{} {}", tag, sol.contact_points);
    hprintln!("stack_{} {}", tag, stack.bytes);
    hprintln!("stack_caller_{} {}", tag, stack.caller);
}

/// Runs one measured solve and prints its lines; `Err` after printing why.
fn run<W>(
    tag: &str,
    model: &Model,
    ws: &mut W,
    f: fn(&Model, &mut W) -> Result<Solution, Error>,
) -> Result<Solution, ()> {
    let (res, stack) = measure(|| f(model, ws));
    if stack.overflow {
        hprintln!(
            "error_{} stack overflowed into .bss ({} bytes)",
            tag,
            stack.bytes
        );
        return Err(());
    }
    match res {
        Ok(sol) => {
            report(tag, &sol, &stack);
            Ok(sol)
        }
        Err(e) => {
            hprintln!("stack_{} {}", tag, stack.bytes);
            hprintln!("error_{} {}", tag, e);
            Err(())
        }
    }
}

// ---------------------------------------------------------------------------
// Envelope checks
// ---------------------------------------------------------------------------

/// The envelope file, written by the host:
/// `dualrub envelope export --from-sweep --margin 5% --samples 64
/// --precision f32 -o firmware/data/envelope.bin` (`ci.sh` regenerates it
/// before the build): rub envelope and healthy (no-rub) band of both rotors,
/// deterministic response ± 5 %, 5 sectors × 64 angle samples each, f32.
#[cfg(envelope)]
static ENVELOPE: &[u8] = include_bytes!("../data/envelope.bin");

/// One band in RAM: ≤ 8 sectors, ≤ 512 samples, f32 values (6.4 KB).
#[cfg(envelope)]
type EnvBand = Band<f32, 8, 512>;

/// The bands the firmware checks against, in `IDS` order.
#[cfg(envelope)]
const IDS: [BandId; 4] = [
    BandId::new(Rotor::Hp, Kind::Rub),
    BandId::new(Rotor::Hp, Kind::Healthy),
    BandId::new(Rotor::Lp, Kind::Rub),
    BandId::new(Rotor::Lp, Kind::Healthy),
];

/// Caller-provided storage for the four bands. It lives in the arena
/// (after the solves), so it costs no static RAM of its own. `new()` is
/// all-zero bytes (ids are set by `load`), so writing it is a memset.
#[cfg(envelope)]
struct EnvStore {
    bands: [EnvBand; 4],
}

#[cfg(envelope)]
impl EnvStore {
    const fn new() -> Self {
        const ZERO_ID: BandId = BandId::new(Rotor::Lp, Kind::Rub);
        EnvStore {
            bands: [
                EnvBand::new(ZERO_ID),
                EnvBand::new(ZERO_ID),
                EnvBand::new(ZERO_ID),
                EnvBand::new(ZERO_ID),
            ],
        }
    }

    fn band(&self, id: BandId) -> Option<&EnvBand> {
        IDS.iter()
            .position(|&i| i == id)
            .and_then(|k| self.bands.get(k))
    }
}

/// A point to check: rotor, LP speed [rad/s], amplitude [m].
#[cfg(envelope)]
#[derive(Clone, Copy)]
struct Probe {
    rotor: Rotor,
    omega1: f64,
    amp: f64,
    /// Measured rub indicator (records only; NaN for the other probes).
    indicator: f64,
}

/// Fixed probes (after the solved ones): below contact on and far above
/// the response, the first rub band, the hysteresis band (inside, between
/// branches, below), the linear response at the LP critical speed (healthy
/// only), and beyond the bands' speed range.
#[cfg(envelope)]
const FIXED: [(Rotor, f64, f64); 9] = [
    (Rotor::Hp, 500.0, 2.3e-5),
    (Rotor::Hp, 500.0, 1.0e-4),
    (Rotor::Hp, 880.0, 2.9e-4),
    (Rotor::Hp, 1110.0, 3.0e-4),
    (Rotor::Hp, 1113.0, 3.09e-4),
    (Rotor::Hp, 1110.0, 2.2e-4),
    (Rotor::Hp, 1065.0, 4.0e-4),
    (Rotor::Lp, 1111.0, 3.9e-4),
    (Rotor::Hp, 1600.0, 1.0e-4),
];

/// Stored probe records written by the host, 656 samples of x_l, y_l, x_h,
/// y_h as i16 counts of 2e-8 m at fs ≈ 2.05·ω1 Hz (10.2 bins between the
/// closest tones, ≥ the 10 `measure` requires): a healthy rotor (800 rad/s, no contact) and one rubbing
/// in each rub band, from a time integration after a 1 s transient
/// (`dualrub simulate --omega W --fs FS --probe-samples 656 --probe-record
/// data/probe-W.bin`), and one on the unstable middle branch of the
/// hysteresis loop at 1111 rad/s, synthesised from the harmonic-balance
/// coefficients of that steady state (a time integration cannot stay on
/// an unstable branch: `dualrub envelope probe-record --omega 1111 --branch
/// middle --fs 2280 --samples 656 -o data/probe-1111.bin`).
#[cfg(envelope)]
static PROBE_RECORDS: [(&str, &[u8]); RECORDS] = [
    ("healthy_800", include_bytes!("../data/probe-800.bin")),
    ("rub_885", include_bytes!("../data/probe-885.bin")),
    ("rub_1065", include_bytes!("../data/probe-1065.bin")),
    ("unstable_1111", include_bytes!("../data/probe-1111.bin")),
];

/// Number of probe records.
#[cfg(envelope)]
const RECORDS: usize = 4;

/// Index in `PROBE_RECORDS` of the record on the unstable branch: its
/// condition must be `anomalous` (not `rub`: the stability-aware rub
/// envelope does not hold the unstable middle branch).
#[cfg(envelope)]
const UNSTABLE_RECORD: usize = 3;

/// Rub-indicator threshold (README, `measure`): above it the spectrum says
/// "rub".
#[cfg(envelope)]
const RUB_THRESHOLD: f64 = 3e-7;

/// Number of probes: r_h f64, r_h f32, r_l f64 of the solves, r_h measured
/// from each probe record, then `FIXED`.
#[cfg(envelope)]
const PROBES: usize = 3 + RECORDS + FIXED.len();

/// The result of one probe.
#[cfg(envelope)]
#[derive(Clone, Copy)]
struct Outcome {
    rub: Verdict,
    healthy: Verdict,
    condition: Condition,
    /// The measured indicator against the file's predicted interval
    /// (`OutOfRange` without a table).
    spectrum: Verdict,
    /// Amplitude + spectrum (`env::diagnose`).
    diagnosis: Diagnosis,
    /// The in-place check on the flash bytes gave the same verdicts as the
    /// check on the loaded (RAM) bands.
    agree: bool,
}

#[cfg(envelope)]
const NO_OUTCOME: Outcome = Outcome {
    rub: Verdict::InvalidInput,
    healthy: Verdict::InvalidInput,
    condition: Condition::InvalidInput,
    spectrum: Verdict::InvalidInput,
    diagnosis: Diagnosis::InvalidInput,
    agree: false,
};

/// Parses (full validation: CRC, structure, values) and loads the four
/// bands into `store`. `#[inline(never)]`: measured.
#[cfg(envelope)]
#[inline(never)]
fn load_envelopes(store: &mut EnvStore) -> Result<EnvelopeFile<'static>, FormatError> {
    let file = EnvelopeFile::parse(ENVELOPE)?;
    for (slot, id) in store.bands.iter_mut().zip(IDS) {
        slot.load(&file, id)?;
    }
    Ok(file)
}

/// Checks every probe against the rub envelope and the healthy band of its
/// rotor, in RAM and in place in flash. `#[inline(never)]`: measured.
#[cfg(envelope)]
#[inline(never)]
fn check_probes(
    store: &EnvStore,
    file: &EnvelopeFile<'static>,
    probes: &[Probe; PROBES],
    out: &mut [Outcome; PROBES],
) {
    for (p, o) in probes.iter().zip(out.iter_mut()) {
        let verdict = |kind| {
            let id = BandId::new(p.rotor, kind);
            let ram = store
                .band(id)
                .map_or(Verdict::OutOfRange, |b| b.check(p.omega1, p.amp));
            let flash = file
                .find(id)
                .map_or(Verdict::OutOfRange, |b| env::check(&b, p.omega1, p.amp));
            (ram, ram == flash)
        };
        let (rub, a) = verdict(Kind::Rub);
        let (healthy, b) = verdict(Kind::Healthy);
        // The HP healthy band is clipped at the clearance: r_h > δ is never
        // healthy (the host's `envelope check` does the same).
        let healthy = env::clip_healthy(healthy, p.rotor, p.amp, DELTA);
        let condition = env::assess(rub, healthy);
        // The spectral side (format v2): the file's predicted interval and
        // threshold of a healthy spectrum.
        let spectrum = file.indicator().map_or(Verdict::OutOfRange, |t| {
            env::check_indicator(&t, p.omega1, p.indicator)
        });
        let threshold = file.indicator_threshold().unwrap_or(RUB_THRESHOLD);
        *o = Outcome {
            rub,
            healthy,
            condition,
            spectrum,
            diagnosis: env::diagnose(condition, p.indicator, threshold),
            agree: a && b,
        };
    }
}

/// Every HP point of a grid above the clearance (ω1 = 0 … 1600 rad/s every
/// 10 rad/s, r_h = δ + 1 µm … 0.6 mm every 5 µm) against the loaded bands:
/// (points, how many were called healthy or both — must be 0).
#[cfg(envelope)]
#[inline(never)]
fn clearance_grid(store: &EnvStore) -> (u32, u32) {
    let (mut points, mut healthy) = (0u32, 0u32);
    let band = |kind| store.band(BandId::new(Rotor::Hp, kind));
    let (Some(rub), Some(hb)) = (band(Kind::Rub), band(Kind::Healthy)) else {
        return (0, 1);
    };
    for i in 0..=160 {
        let w = 10.0 * i as f64;
        let mut r = DELTA + 1e-6;
        while r <= 6e-4 {
            let c = env::assess(
                rub.check(w, r),
                env::clip_healthy(hb.check(w, r), Rotor::Hp, r, DELTA),
            );
            points += 1;
            if c == Condition::Healthy || c == Condition::Both {
                healthy += 1;
            }
            r += 5e-6;
        }
    }
    (points, healthy)
}

/// Runs `measure` on one stored record. `#[inline(never)]`: measured.
#[cfg(envelope)]
#[inline(never)]
fn measure_one(m: &mut Measure<Nh5>, bytes: &'static [u8]) -> Result<Summary, &'static str> {
    let rec = ProbeRecord::parse(bytes).map_err(|_| "probe record rejected")?;
    measure_record(m, &rec).map_err(|_| "measure failed on a probe record")
}

/// Measures every probe record in the arena, prints one `measure_<i>` line
/// each and the stack; returns (ω1, r_h) of each for the envelope checks.
#[cfg(envelope)]
#[inline(never)]
fn measure_records(arena: &mut Arena) -> Result<[(f64, f64, f64); RECORDS], &'static str> {
    // SAFETY: writing a union field is always sound; then we borrow the
    // field we wrote.
    let m: &mut Measure<Nh5> = unsafe {
        ptr::write(
            ptr::addr_of_mut!(arena.meas),
            ManuallyDrop::new(Measure::new()),
        );
        &mut arena.meas
    };
    hprintln!("measure_state_bytes {}", size_of::<Measure<Nh5>>());
    let mut out = [(0.0, 0.0, 0.0); RECORDS];
    let mut stack_max = 0;
    for (i, (name, bytes)) in PROBE_RECORDS.iter().enumerate() {
        let (res, stack) = measure(|| measure_one(m, bytes));
        if stack.overflow {
            return Err("stack overflow in measure");
        }
        stack_max = stack_max.max(stack.bytes);
        let s = res?;
        let cfg = *m.config();
        hprintln!(
            "measure_{} record={} samples={} fs={:e} omega1={:e} omega2={:e} r_l={:e} r_h={:e} indicator={:e} indicator_raw={:e} spectrum={}",
            i,
            name,
            s.samples,
            cfg.fs,
            cfg.omega1,
            cfg.omega2,
            s.r_l,
            s.r_h,
            s.rub_indicator,
            s.rub_indicator_raw,
            if s.rub_indicator > RUB_THRESHOLD { "rub" } else { "healthy" }
        );
        out[i] = (cfg.omega1, s.r_h, s.rub_indicator);
    }
    hprintln!("stack_measure {}", stack_max);
    Ok(out)
}

/// Switches the arena to the envelope storage (after the solves). Out of
/// line so that a temporary, if any, is not part of `main`'s frame.
#[cfg(envelope)]
#[inline(never)]
fn env_store(arena: &'static mut Arena) -> &'static mut EnvStore {
    // SAFETY: writing a union field is always sound; then we borrow the
    // field we wrote.
    unsafe {
        ptr::write(
            ptr::addr_of_mut!(arena.env),
            ManuallyDrop::new(EnvStore::new()),
        );
        &mut arena.env
    }
}

/// Loads the envelope, checks the probes (the solved amplitudes first),
/// prints one `verdict_<i>` line per probe. Fails if the file is rejected,
/// if RAM and flash checks disagree, if a solved amplitude is not inside
/// its rub envelope (the envelope is the same model's response ± 5 %), or
/// if the probe beyond 1500 rad/s is not out of range.
#[cfg(envelope)]
#[inline(never)]
fn check_envelope(
    arena: &'static mut Arena,
    s64: &Solution,
    s32: &Solution,
) -> Result<(), &'static str> {
    for s in [s64, s32] {
        if !(s.r_h.is_finite() && s.r_h > 0.0 && s.r_l.is_finite() && s.r_l > 0.0) {
            return Err("non-finite or non-positive amplitude");
        }
    }
    hprintln!("envelope_bytes {}", ENVELOPE.len());
    let crc = ENVELOPE
        .len()
        .checked_sub(4)
        .and_then(|n| ENVELOPE.get(n..))
        .map_or(0, |c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
    hprintln!("envelope_crc {:#010x}", crc);
    hprintln!("envelope_store_bytes {}", size_of::<EnvStore>());
    let measured = measure_records(&mut *arena)?;
    let store = env_store(arena);
    let (loaded, stack) = measure(|| load_envelopes(store));
    hprintln!("stack_env_load {}", stack.bytes);
    let file = match loaded {
        Ok(f) => f,
        Err(e) => {
            hprintln!("error_envelope_load {}", e);
            return Err("envelope file rejected");
        }
    };
    hprintln!("envelope_version {}", file.version());
    hprintln!("envelope_bands {}", file.band_count());
    hprintln!(
        "envelope_indicator_cells {}",
        file.indicator().map_or(0, |t| {
            use env::IndicatorSource;
            t.cell_count()
        })
    );
    hprintln!("envelope_samples {}", file.sample_total());

    let probe = |rotor, omega1, amp| Probe {
        rotor,
        omega1,
        amp,
        indicator: f64::NAN,
    };
    let mut probes = [probe(Rotor::Hp, 0.0, 0.0); PROBES];
    probes[0] = probe(Rotor::Hp, s64.omega1, s64.r_h);
    probes[1] = probe(Rotor::Hp, s32.omega1, s32.r_h);
    probes[2] = probe(Rotor::Lp, s64.omega1, s64.r_l);
    for (p, m) in probes[3..3 + RECORDS].iter_mut().zip(measured.iter()) {
        *p = Probe {
            indicator: m.2,
            ..probe(Rotor::Hp, m.0, m.1)
        };
    }
    for (p, &(rotor, omega1, amp)) in probes[3 + RECORDS..].iter_mut().zip(FIXED.iter()) {
        *p = probe(rotor, omega1, amp);
    }
    let mut out = [NO_OUTCOME; PROBES];
    let ((), stack) = measure(|| check_probes(store, &file, &probes, &mut out));
    hprintln!("stack_env_check {}", stack.bytes);
    hprintln!("stack_caller_env_check {}", stack.caller);
    if stack.overflow {
        return Err("stack overflow in the envelope checks");
    }

    let mut result = Ok(());
    for (i, (p, o)) in probes.iter().zip(out.iter()).enumerate() {
        let (ra, rb) = o.rub.distances();
        let (ha, hb) = o.healthy.distances();
        // Probes 3..3+RECORDS are the measured records: name them.
        let source = i
            .checked_sub(3)
            .and_then(|k| PROBE_RECORDS.get(k))
            .map_or("point", |r| r.0);
        hprint!(
            "verdict_{} source={} rotor={} omega={:e} amp={:e} rub={} rub_above={:e} rub_below={:e} healthy={} healthy_above={:e} healthy_below={:e} condition={}",
            i,
            source,
            p.rotor.name(),
            p.omega1,
            p.amp,
            o.rub.code(),
            ra,
            rb,
            o.healthy.code(),
            ha,
            hb,
            o.condition.code()
        );
        if p.indicator.is_finite() {
            let (sa, sb) = o.spectrum.distances();
            hprintln!(
                " indicator={:e} spectrum={} spectrum_above={:e} spectrum_below={:e} diagnosis={}",
                p.indicator,
                o.spectrum.code(),
                sa,
                sb,
                o.diagnosis.code()
            );
        } else {
            hprintln!();
        }
        if !o.agree {
            result = Err("RAM and in-place (flash) checks disagree");
        }
    }
    let (points, healthy) = clearance_grid(store);
    hprintln!("clearance_grid_points {}", points);
    hprintln!("clearance_grid_healthy_above_delta {}", healthy);
    if healthy != 0 {
        result = Err("an HP amplitude above delta was called healthy");
    }
    if !out[..3].iter().all(|o| o.rub.is_inside()) {
        return Err("a solved amplitude is outside its rub envelope");
    }
    let unstable = &out[3 + UNSTABLE_RECORD];
    if unstable.condition != Condition::Anomalous || unstable.diagnosis != Diagnosis::Anomalous {
        return Err("the record on the unstable branch is not anomalous");
    }
    if out[PROBES - 1].condition != Condition::OutOfRange {
        return Err("the probe beyond 1500 rad/s is not out of range");
    }
    result
}

/// Baseline and `no-envelope` builds: no envelope checks.
#[cfg(not(envelope))]
fn check_envelope(
    _: &'static mut Arena,
    s64: &Solution,
    s32: &Solution,
) -> Result<(), &'static str> {
    for s in [s64, s32] {
        if !(s.r_h.is_finite() && s.r_h > 0.0 && s.r_l.is_finite() && s.r_l > 0.0) {
            return Err("non-finite or non-positive amplitude");
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Entry, exit, faults
// ---------------------------------------------------------------------------

fn exit(ok: bool) -> ! {
    hprintln!("status {}", if ok { "ok" } else { "fail" });
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached without a semihosting host.
    loop {
        cortex_m::asm::bkpt();
    }
}

#[entry]
fn main() -> ! {
    // `#[entry]` turns this into a `&'static mut Arena`, handed out once.
    static mut ARENA: Arena = Arena {
        f64: ManuallyDrop::new(Workspace64::new()),
    };
    // The model (six 8×8 f64 matrices, ~3.3 KB) is an input of `solve`, not
    // part of its stack: keep it in `.bss` too.
    #[cfg(not(feature = "baseline"))]
    static mut MODEL: MaybeUninit<RotorModel> = MaybeUninit::uninit();

    hprintln!("firmware dualrub-firmware {}", env!("CARGO_PKG_VERSION"));
    hprintln!("omega1 {}", OMEGA1);
    hprintln!("workspace64_bytes {}", size_of::<Workspace64>());
    hprintln!("workspace32_bytes {}", size_of::<Workspace32>());
    hprintln!("model_bytes {}", size_of::<RotorModel>());
    hprintln!("stack_region_bytes {}", stack_top() - stack_bottom());
    #[cfg(not(feature = "baseline"))]
    let model: &Model = init_model(MODEL);
    #[cfg(feature = "baseline")]
    let model: &Model = &();

    // SAFETY: the arena was initialised with the f64 field.
    let ws64: &mut Workspace64 = unsafe { &mut ARENA.f64 };
    let s64 = run("f64", model, ws64, solve64);

    // Switch the arena to the f32 workspace (ends the f64 borrow). Writing a
    // union field is always sound; `new()` is all-zero, so this is a memset.
    // SAFETY: we write, then read, the same field.
    let ws32: &mut Workspace32 = unsafe {
        ptr::write(
            ptr::addr_of_mut!(ARENA.f32),
            ManuallyDrop::new(Workspace32::new()),
        );
        &mut ARENA.f32
    };
    let s32 = run("f32", model, ws32, solve32);

    let (Ok(s64), Ok(s32)) = (s64, s32) else {
        exit(false)
    };
    if s64.r_h > 0.0 {
        let d = s32.r_h - s64.r_h;
        let d = if d < 0.0 { -d } else { d };
        hprintln!("rel_diff_r_h_f32_f64 {:e}", d / s64.r_h);
    }
    if let Err(why) = check_envelope(ARENA, &s64, &s32) {
        hprintln!("error_envelope {}", why);
        exit(false);
    }
    exit(true)
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    hprintln!("error_hardfault pc={:#010x} lr={:#010x}", ef.pc(), ef.lr());
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    hprintln!("error_unexpected_exception {}", irqn);
    debug::exit(debug::EXIT_FAILURE);
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("error_panic {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}
