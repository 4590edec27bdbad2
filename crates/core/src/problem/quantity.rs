//! The one table of sample quantities: for every number a [`Sample`] carries, its output
//! name, SI unit, description, where it is written and how it is read from a sample.
//! The CSV columns, the four sampled MCAP channels (their JSON Schemas and messages) and
//! the sweep file of `sedof hill` are all generated from [`QUANTITIES`]; adding a
//! quantity is one line here (plus its [`Sample`] field).
//!
//! The equations behind the quantities (seed paper, Günther & Schmitt): lengths and
//! velocities of the three-element model (Fig. 1), `F_PDE = d_PDE · dl_AE/dt` with
//! `d_PDE` of Eq. (4), the emergent gearing ratio `kappa_eff = (dl_SE/dt)/(dl_M/dt)` (the
//! quantity Eq. 8 holds fixed), powers and the energy balance of Section 3.2, the
//! enthalpy rate of Eq. (20), the efficiency of Eq. (21) and the maintenance heat of
//! Eq. (22).
//!
//! Order: the table's order is the CSV's column order, and within each MCAP channel the
//! order of its fields: first the time stamp (`t`, [`Home::Time`]), then the channel's
//! own quantities, then the quantities it repeats ([`Quantity::also`]).

use super::sample::Sample;

/// A sampled MCAP channel (one message per output sample).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `/muscle/state`: lengths, velocities, activation.
    State,
    /// `/muscle/forces`: forces of the muscle and its elements.
    Forces,
    /// `/muscle/energy`: powers, energies, the energy balance.
    Energy,
    /// `/protocol`: what holds the outer end.
    Protocol,
}

impl Channel {
    /// Every sampled channel, in the order the MCAP file creates them.
    pub const ALL: [Channel; 4] = [Channel::State, Channel::Forces, Channel::Energy, Channel::Protocol];
}

/// Where a quantity is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Home {
    /// The time stamp: the first CSV column and the first field of every channel.
    Time,
    /// One MCAP channel (and the CSV unless [`Quantity::csv`] is false).
    Mcap(Channel),
    /// The CSV only.
    CsvOnly,
}

/// How a quantity is read from a sample.
#[derive(Debug, Clone, Copy)]
pub enum Read {
    /// Defined at every sample.
    Num(fn(&Sample) -> f64),
    /// Undefined at some samples (an empty CSV cell; left out of the MCAP message).
    Opt(fn(&Sample) -> Option<f64>),
}

impl Read {
    /// The value at `s` (`None` where undefined).
    #[inline]
    pub fn value(&self, s: &Sample) -> Option<f64> {
        match self {
            Read::Num(g) => Some(g(s)),
            Read::Opt(g) => g(s),
        }
    }
}

/// One sample quantity.
#[derive(Debug, Clone, Copy)]
pub struct Quantity {
    /// Output name: CSV column, JSON key (a plain identifier).
    pub name: &'static str,
    /// SI unit (`1` for dimensionless).
    pub unit: &'static str,
    /// What it is, for schemas and documentation (without the unit).
    pub doc: &'static str,
    /// Where it is written.
    pub home: Home,
    /// A second channel that repeats it after its own quantities.
    pub also: Option<Channel>,
    /// Whether it is a CSV column.
    pub csv: bool,
    /// How it is read.
    pub read: Read,
}

impl Quantity {
    /// Whether the MCAP channel `c` carries this quantity.
    pub fn in_channel(&self, c: Channel) -> bool {
        self.home == Home::Time || self.home == Home::Mcap(c) || self.also == Some(c)
    }

    /// The CSV header cell `name [unit]`.
    pub fn header(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }

    /// The same quantity, repeated in channel `c` too.
    const fn also(mut self, c: Channel) -> Self {
        self.also = Some(c);
        self
    }

    /// The same quantity, left out of the CSV (its columns are kept stable).
    const fn not_in_csv(mut self) -> Self {
        self.csv = false;
        self
    }
}

const fn num(name: &'static str, unit: &'static str, home: Home, doc: &'static str, g: fn(&Sample) -> f64) -> Quantity {
    Quantity { name, unit, doc, home, also: None, csv: true, read: Read::Num(g) }
}

const fn opt(
    name: &'static str,
    unit: &'static str,
    home: Home,
    doc: &'static str,
    g: fn(&Sample) -> Option<f64>,
) -> Quantity {
    Quantity { name, unit, doc, home, also: None, csv: true, read: Read::Opt(g) }
}

const TIME: Home = Home::Time;
const STATE: Home = Home::Mcap(Channel::State);
const FORCES: Home = Home::Mcap(Channel::Forces);
const ENERGY: Home = Home::Mcap(Channel::Energy);
const PROTOCOL: Home = Home::Mcap(Channel::Protocol);
const CSV: Home = Home::CsvOnly;
const INPUT: &str = "Input signal: neural excitation u with activation dynamics, else equal to q";

/// Every quantity a [`Sample`] carries, in CSV order (see the module documentation).
pub const QUANTITIES: [Quantity; 44] = [
    num("t", "s", TIME, "Simulation time", |s| s.state.t),
    num("q", "1", STATE, "Activation q in [0, 1]", |s| s.state.q).also(Channel::Protocol),
    num("u", "1", STATE, INPUT, |s| s.state.u).also(Channel::Protocol),
    num("l_m", "m", STATE, "Muscle length l_M (outer end)", |s| s.state.l_m),
    num("l_se", "m", STATE, "Serial elastic element length l_SE", |s| s.state.l_se),
    num("l_ae", "m", STATE, "Active element (= parallel damper) length l_AE = l_M - l_SE", |s| s.state.l_ae),
    num("v_m", "m/s", STATE, "Muscle velocity dl_M/dt (shortening negative)", |s| s.state.v_m),
    num("v_se", "m/s", STATE, "SE velocity dl_SE/dt", |s| s.state.v_se),
    num("v_ae", "m/s", STATE, "AE velocity dl_AE/dt", |s| s.state.v_ae),
    num("a_m", "m/s^2", STATE, "Muscle acceleration d2l_M/dt2 (inertial phases, else 0)", |s| s.state.a_m).not_in_csv(),
    num("f_m", "N", FORCES, "Muscle force F_M at the outer end", |s| s.state.f_m),
    num("f_se", "N", FORCES, "Elastic force of the serial element F_SE(l_SE)", |s| s.state.f_se),
    num("f_ae", "N", FORCES, "Active element force F_AE", |s| s.state.f_ae),
    num("f_m0", "N", FORCES, "Isometric force F_M,0 = q * F_AE,max * f_L(l_AE)", |s| s.state.f_m0).not_in_csv(),
    num("f_pde", "N", FORCES, "Parallel damper force F_PDE = d_PDE * dl_AE/dt", |s| s.state.f_pde),
    num("d_pde", "N*s/m", FORCES, "Parallel damper coefficient d_PDE(F_M) of Eq. 4", |s| s.state.d_pde),
    num("f_sde", "N", FORCES, "Serial damper force (0 without a serial damper)", |s| s.state.f_sde),
    num("d_se", "N*s/m", FORCES, "Serial damper coefficient (0 without a serial damper)", |s| s.state.d_se),
    opt(
        "kappa_eff",
        "1",
        STATE,
        "Emergent gearing ratio (dl_SE/dt)/(dl_M/dt), cf. Eq. 8; absent while |dl_M/dt| < 1e-9 m/s",
        |s| s.kappa_eff,
    ),
    opt("cmd_length", "m", PROTOCOL, "Commanded muscle length (kinematic phases, else absent)", |s| s.cmd_length),
    opt("cmd_force", "N", PROTOCOL, "Commanded force (force-clamp phases, else absent)", |s| s.cmd_force),
    opt(
        "load_velocity",
        "m/s",
        PROTOCOL,
        "Velocity of the load (inertial phases after release, else absent)",
        |s| s.load_velocity,
    )
    .not_in_csv(),
    num("p_m", "W", ENERGY, "Power into the muscle P_M = F_M * dl_M/dt", |s| s.p_m),
    num("p_ae", "W", ENERGY, "Active element power P_AE = F_AE * dl_AE/dt", |s| s.p_ae),
    num(
        "p_pde",
        "W",
        ENERGY,
        "Power dissipated in the parallel damper d_PDE * (dl_AE/dt)^2 (shortening heat rate h)",
        |s| s.p_pde,
    ),
    num("p_se", "W", ENERGY, "Serial element power F_SE * dl_SE/dt (under gearing F_M * dl_SE/dt)", |s| s.p_se),
    num("p_sde", "W", ENERGY, "Power dissipated in the serial damper", |s| s.p_sde),
    num("e_se", "J", ENERGY, "Energy stored in the serial element", |s| s.e_se),
    num(
        "w_m",
        "J",
        ENERGY,
        "Work done on the muscle W_M, running integral of P_M plus work at events",
        |s| s.w_m,
    ),
    num("w_ae", "J", ENERGY, "Running integral of P_AE, W_AE", |s| s.w_ae),
    num("q_pde", "J", ENERGY, "Heat dissipated in the parallel damper so far, Q_PDE", |s| s.q_pde),
    num("q_sde", "J", ENERGY, "Heat dissipated in the serial damper so far, Q_SDE", |s| s.q_sde),
    num("q_events", "J", ENERGY, "Energy lost at events so far", |s| s.q_events),
    num(
        "residual",
        "J",
        ENERGY,
        "Energy-balance residual W_M - (W_AE + Q_PDE + Q_SDE + (E_SE - E_SE(0)) + (E_PEE - E_PEE(0)) + Q_events); 0 up to solver error",
        |s| s.residual,
    ),
    num("h0", "W", ENERGY, "Maintenance heat rate h_0 (Eq. 22) scaled by q * f_L(l_AE)", |s| s.h0),
    num("q_h0", "J", CSV, "Maintenance heat so far, Q_h0 = integral of h_0 dt (Eq. 22)", |s| s.q_h0),
    num("enthalpy_rate", "W", ENERGY, "Enthalpy rate H = -F_M * dl_M/dt + h + h_0 (Eq. 20)", |s| s.enthalpy_rate),
    opt(
        "efficiency",
        "1",
        ENERGY,
        "Mechanical efficiency -F_M * dl_M/dt / H (Eq. 21); absent unless the muscle shortens and does work",
        |s| s.efficiency,
    ),
    opt(
        "se_share",
        "1",
        ENERGY,
        "Share of the muscle power taken by the SE, P_SE / P_M (Section 3.3); absent where |P_M| is negligible",
        |s| s.se_share,
    ),
    num(
        "ae_rate",
        "W",
        ENERGY,
        "AE-side energy rate H_AE = -F_AE * dl_AE/dt + h_0 = H + P_SE: what the active element turns over, without the SE's storage or recoil (equals H at an equilibrium-closure steady state)",
        |s| s.ae_rate,
    ),
    opt(
        "ae_efficiency",
        "1",
        ENERGY,
        "AE-side efficiency -F_M * dl_AE/dt / H_AE (work the contractile side delivers into the SE); absent unless that work is positive",
        |s| s.ae_efficiency,
    ),
    // Issue 22, last so that every older column and field keeps its place (0 without a
    // parallel elastic element; see docs/model.md, "Parallel elastic element").
    num("f_pee", "N", FORCES, "Parallel elastic element force F_PEE(l_AE) (0 without a PEE)", |s| s.state.f_pee),
    num("p_pee", "W", ENERGY, "Parallel elastic element power F_PEE * dl_AE/dt = dE_PEE/dt (0 without a PEE)", |s| s.p_pee),
    num("e_pee", "J", ENERGY, "Energy stored in the parallel elastic element (0 without a PEE)", |s| s.e_pee),
];

/// The quantity named `name`.
pub fn find(name: &str) -> Option<&'static Quantity> {
    QUANTITIES.iter().find(|q| q.name == name)
}

/// The unit of the quantity named `name`.
pub fn unit(name: &str) -> Option<&'static str> {
    find(name).map(|q| q.unit)
}

/// The fields of MCAP channel `c`, in order: the time stamp, the channel's own
/// quantities, then those it repeats.
pub fn channel_fields(c: Channel) -> impl Iterator<Item = &'static Quantity> {
    let time = QUANTITIES.iter().filter(|q| q.home == Home::Time);
    let own = QUANTITIES.iter().filter(move |q| q.home == Home::Mcap(c));
    let repeated = QUANTITIES.iter().filter(move |q| q.also == Some(c));
    time.chain(own).chain(repeated)
}

/// The CSV columns, in order.
pub fn csv_columns() -> impl Iterator<Item = &'static Quantity> {
    QUANTITIES.iter().filter(|q| q.csv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_plain_identifiers_and_t_comes_first() {
        for (i, q) in QUANTITIES.iter().enumerate() {
            assert!(q.name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'), "{}", q.name);
            assert!(QUANTITIES[..i].iter().all(|p| p.name != q.name), "{} twice", q.name);
            assert!(!q.doc.is_empty() && !q.unit.is_empty(), "{}", q.name);
            assert!(q.also.is_none_or(|c| q.home != Home::Mcap(c)), "{} repeated in its own channel", q.name);
        }
        assert_eq!(QUANTITIES[0].name, "t");
        assert!(QUANTITIES.iter().skip(1).all(|q| q.home != Home::Time), "one time stamp");
        assert!(QUANTITIES.iter().all(|q| q.home != Home::CsvOnly || q.csv), "a CSV-only quantity is in the CSV");
    }

    #[test]
    fn every_reader_reads_its_own_field() {
        let mut s = Sample { kappa_eff: Some(0.5), efficiency: Some(0.25), ..Sample::default() };
        s.state.l_m = 0.06;
        s.residual = -3e-9;
        assert_eq!(find("l_m").unwrap().read.value(&s), Some(0.06));
        assert_eq!(find("residual").unwrap().read.value(&s), Some(-3e-9));
        assert_eq!(find("kappa_eff").unwrap().read.value(&s), Some(0.5));
        assert_eq!(find("se_share").unwrap().read.value(&s), None);
        assert_eq!(unit("d_pde"), Some("N*s/m"));
        assert_eq!(unit("nope"), None);
        let protocol: Vec<&str> = channel_fields(Channel::Protocol).map(|q| q.name).collect();
        assert_eq!(protocol, ["t", "cmd_length", "cmd_force", "load_velocity", "q", "u"]);
    }
}
