//! The scenario file as written: serde types that keep the span of every value.
//!
//! Every dimensional value is a [`Q`]: a bare number in SI or a string with units
//! (`"37.4 kN/mm"`), or `"$name"` to use a named parameter of `[parameters]`. Unknown keys are
//! errors (`deny_unknown_fields`), so a misspelt key never runs silently with a default.

use std::borrow::Cow;
use std::collections::BTreeMap;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::{Deserialize, Deserializer};

/// A value with its byte span in the scenario text.
#[derive(Clone, Debug)]
pub struct Sp<T>(pub toml::Spanned<T>);

impl<T> Sp<T> {
    pub fn get(&self) -> &T {
        self.0.get_ref()
    }
    pub fn span(&self) -> std::ops::Range<usize> {
        self.0.span()
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Sp<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        toml::Spanned::<T>::deserialize(d).map(Sp)
    }
}

impl<T: JsonSchema> JsonSchema for Sp<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }
    fn json_schema(g: &mut SchemaGenerator) -> Schema {
        T::json_schema(g)
    }
}

/// A number or a string, as the file has it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum RawNumber {
    Number(f64),
    Text(String),
}

/// A quantity: SI number, string with units, or `"$parameter"`.
#[derive(Clone, Debug, Deserialize)]
#[serde(transparent)]
pub struct Q(pub Sp<RawNumber>);

impl JsonSchema for Q {
    fn schema_name() -> Cow<'static, str> {
        "Quantity".into()
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "description": "A number in SI units, a string with units such as \"37.4 kN/mm\", \"60 km/h\", \"27 permille\", or \"$name\" for a named parameter",
            "anyOf": [
                { "type": "number" },
                { "type": "string", "pattern": "^\\s*([-+]?(\\d+\\.?\\d*|\\.\\d+)([eE][-+]?\\d+)?\\s*.*|\\$[A-Za-z_][A-Za-z0-9_]*)$" }
            ]
        })
    }
}

pub type SStr = Sp<String>;

/// Name and description of the scenario.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    pub name: Option<String>,
    pub description: Option<String>,
}

/// Physical constants.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawConstants {
    /// Gravitational acceleration; default "9.81 m/s^2".
    pub g: Option<Q>,
}

/// Running resistance of a vehicle. `model` chooses the law; each law takes its own keys:
/// davis: a \[N\], b [N s/m], c [N s^2/m^2];
/// strahl: f0, f2 \[permille\], dv [speed, default 0];
/// sauthoff: f0, f1, f2 \[permille\], dv [speed, default 15 km/h];
/// traction_unit: f_driving0, f_carrying0, f2 \[permille\], driving_mass [mass, default all of
/// the vehicle], dv [default 15 km/h];
/// specific_kmh (TB/T 1407 form w0 = a + b V + c V^2 in N/kN, V in km/h): a, b, c as plain numbers;
/// none.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawResistance {
    pub model: SStr,
    pub a: Option<Q>,
    pub b: Option<Q>,
    pub c: Option<Q>,
    pub f0: Option<Q>,
    pub f1: Option<Q>,
    pub f2: Option<Q>,
    pub f_driving0: Option<Q>,
    pub f_carrying0: Option<Q>,
    pub driving_mass: Option<Q>,
    pub dv: Option<Q>,
}

/// Breakaway resistance: `specific` (e.g. "5 permille", i.e. N/kN) at standstill, fading
/// linearly to zero at `fade_speed` (default 5 km/h).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStartingResistance {
    pub specific: Q,
    pub fade_speed: Option<Q>,
}

/// Tractive-effort envelope at the wheel rims of a traction unit.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawTraction {
    /// Starting (maximum) tractive effort.
    pub max_force: Q,
    /// Power at the wheel rims (omit for a pure force limit); or give `power_chain`.
    pub power: Option<Q>,
    /// The power at the rims from an efficiency chain.
    pub power_chain: Option<RawPowerChain>,
    /// Maximum speed; the force falls to zero over the last 0.5 m/s below it.
    pub max_speed: Option<Q>,
    /// Time constant of the force build-up (default 0: the force follows the throttle at once).
    pub response_time: Option<Q>,
    /// Adhesion limit of the driven axles (an ideal slip control).
    pub adhesion: Option<RawAdhesion>,
}

/// P_wheel = (engine − Σ auxiliaries) × efficiency (seed 003: 839 kW, 85 and 25 kW of
/// auxiliaries, 0.6 for alternator, converter, motors and gears: 437.4 kW).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPowerChain {
    pub engine: Q,
    #[serde(default)]
    pub auxiliaries: Vec<Q>,
    /// Efficiency of the rest of the chain to the rims.
    pub efficiency: Q,
}

/// Adhesion limit F = Σ_axles μ(V) f_rail m_adh g / n. `law`: "curtius_kniffler" (default), "kother",
/// "nouvion" (mu0), "hyperbolic" (mu0, k per speed), "tbt_ss", "tbt_df4", or "general"
/// (μ = w (a/(b + V) + c) with V and b in km/h: a plain number, b a speed, c, w plain numbers).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawAdhesion {
    /// Default "curtius_kniffler".
    pub law: Option<SStr>,
    /// Number of driven axles, spread evenly over the vehicle's length.
    pub axles: Sp<i64>,
    /// Mass on the driven axles (default: the vehicle's mass).
    pub adhesive_mass: Option<Q>,
    pub mu0: Option<Q>,
    /// Decay of the hyperbolic law, per speed, e.g. "0.004 1/(km/h)".
    pub k: Option<Q>,
    pub a: Option<Q>,
    pub b: Option<Q>,
    pub c: Option<Q>,
    pub w: Option<Q>,
}

/// A time window or a zone of the line with another friction level: give one of `mu0`
/// (absolute; needs `rail.mu0`), `scale` (relative) or `condition` (dry, wet, watered, leaves,
/// lubricated). The level ramps linearly over `ramp` after `from` and after `to`.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStretch {
    pub from: Q,
    pub to: Q,
    pub ramp: Option<Q>,
    pub mu0: Option<Q>,
    pub scale: Option<Q>,
    pub condition: Option<SStr>,
    /// The axles it acts on, numbered from 1 as in the signals (default: every axle).
    pub axles: Option<Sp<Vec<i64>>>,
}

/// A rotational inertia of a drive.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawNode {
    pub name: SStr,
    pub inertia: Q,
}

/// A spring-damper between two nodes (twist = angle of `from`/ratio − angle of `to`).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSpring {
    pub name: SStr,
    pub from: SStr,
    pub to: SStr,
    /// Torsional stiffness (or `curve`).
    pub stiffness: Option<Q>,
    /// Default 0.
    pub damping: Option<Q>,
    /// Speed ratio from/to of a gear mesh (default 1).
    pub ratio: Option<Q>,
    /// Total clearance of a gear mesh: no torque inside ±backlash/2.
    pub backlash: Option<Q>,
    /// A piecewise-linear characteristic [[twist, torque], ...] through the origin, instead of
    /// `stiffness`.
    pub curve: Option<Sp<Vec<[Q; 2]>>>,
}

/// A wheel of a drive on the rail.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawWheel {
    pub name: SStr,
    pub node: SStr,
    pub radius: Q,
    /// Static wheel load.
    pub load: Q,
    /// Distance behind the train's front (default 0).
    pub offset: Option<Q>,
    /// The train's first axle, for the rail condition (default false).
    pub leading: Option<bool>,
    /// "left", "right" or "centre" (default): the rail whose irregularity it feels.
    pub side: Option<SStr>,
    /// The drive's wheelset mass the wheel belongs to (default: the vehicle's body).
    pub mass: Option<SStr>,
    /// The unbalanced force of the drive's coupling (seed-001 eq. 3) as a share of the static
    /// wheel load, e.g. "0.5 %": a wheel load change of that amplitude at the wheel's rotation.
    pub unbalance: Option<Q>,
}

/// A drive preset: `type` ("seed000", "seed002", "eu11", "nose_suspended"), the `name` its
/// elements are prefixed with, the wheels' `offset` behind the vehicle's front, `leading`, the
/// motor's `torque` and `motor_type`, for a preset with a wheelset mass the `bogie` mass of
/// the drive it stands under (default: K_px to the body), and `parameters` (quantities with
/// units) replacing the preset's defaults.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPreset {
    #[serde(rename = "type")]
    pub kind: SStr,
    pub name: SStr,
    pub offset: Option<Q>,
    pub leading: Option<bool>,
    pub torque: Option<Q>,
    pub motor_type: Option<SStr>,
    pub bogie: Option<SStr>,
    #[serde(default)]
    pub parameters: BTreeMap<String, Q>,
}

/// A translational mass of a drive (a wheelset, a bogie frame), part of its vehicle's mass.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMass {
    pub name: SStr,
    pub mass: Q,
    /// The mass this one stands under for the load transfer (a wheelset's bogie).
    pub bogie: Option<SStr>,
}

/// A longitudinal spring-damper between two masses or a mass and "body" (the vehicle's body).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    pub name: SStr,
    pub from: SStr,
    pub to: SStr,
    pub stiffness: Q,
    /// Default 0.
    pub damping: Option<Q>,
    /// Height above the rail where it acts, for the load transfer (default 0).
    pub height: Option<Q>,
}

/// A motor of a drive: torque on a node through a ratio.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMotor {
    pub name: SStr,
    pub node: SStr,
    /// T_node = ratio × T_motor (default 1).
    pub ratio: Option<Q>,
    /// Torque command at the motor shaft (a wheel-slip controller modulates it); not for a
    /// motor under open-loop V/f control.
    pub torque: Option<Q>,
    /// A `[motor_types]` name; without it the motor is ideal (its torque is the command).
    #[serde(rename = "type")]
    pub kind: Option<SStr>,
}

/// A motor type. `model = "torque_source"`: `response_time`, `rate_limit`, `max_torque`,
/// `max_power`, `critical_speed`, `max_speed`, `efficiency`. `model = "induction"`: the machine
/// (`pole_pairs`, `stator_inductance`, `rotor_inductance`, `magnetising_inductance`,
/// `stator_resistance`, `rotor_resistance`), its inverter (`supply`, `modulation`,
/// `inverter_efficiency`) and its control: `control = "v_f"` (`frequency`, `voltage`,
/// `voltage_measure`, `frequency_rise`, `voltage_rise`) or `control = "field_oriented"`
/// (`rated_flux`, `max_current`, `max_power`, `current_time_constant`, `voltage_margin`).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMotorType {
    pub model: SStr,
    pub response_time: Option<Q>,
    pub rate_limit: Option<Q>,
    pub max_torque: Option<Q>,
    pub max_power: Option<Q>,
    pub critical_speed: Option<Q>,
    pub max_speed: Option<Q>,
    pub efficiency: Option<Q>,
    pub pole_pairs: Option<Q>,
    pub stator_inductance: Option<Q>,
    pub rotor_inductance: Option<Q>,
    pub magnetising_inductance: Option<Q>,
    pub stator_resistance: Option<Q>,
    pub rotor_resistance: Option<Q>,
    pub supply: Option<SStr>,
    /// "sine", "space_vector" (default) or "six_step".
    pub modulation: Option<SStr>,
    pub inverter_efficiency: Option<Q>,
    /// "v_f" or "field_oriented".
    pub control: Option<SStr>,
    pub frequency: Option<Q>,
    pub voltage: Option<Q>,
    /// What `voltage` is: "phase_peak", "phase_rms", "line_peak", "line_rms" or "dc_link"
    /// (the DC-link voltage at the inverter's full modulation).
    pub voltage_measure: Option<SStr>,
    pub frequency_rise: Option<Q>,
    pub voltage_rise: Option<Q>,
    /// Rotor flux linkage amplitude below base speed.
    pub rated_flux: Option<Q>,
    /// Stator current limit, phase RMS.
    pub max_current: Option<Q>,
    pub current_time_constant: Option<Q>,
    pub voltage_margin: Option<Q>,
}

/// A supply of inverters. `type = "dc"`: a stiff DC link of `voltage`. `type = "ac"`: a line of
/// `voltage` (RMS) and `frequency` through transformer (`secondary_voltage` RMS,
/// `winding_resistance`) and four-quadrant converter (`converter_efficiency`, `max_current`
/// RMS, `current_time_constant`) to a DC link (`dc_voltage`, `capacitance`,
/// `voltage_bandwidth`).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSupply {
    #[serde(rename = "type")]
    pub kind: SStr,
    pub voltage: Option<Q>,
    pub frequency: Option<Q>,
    pub secondary_voltage: Option<Q>,
    pub winding_resistance: Option<Q>,
    pub converter_efficiency: Option<Q>,
    pub max_current: Option<Q>,
    pub current_time_constant: Option<Q>,
    pub dc_voltage: Option<Q>,
    pub capacitance: Option<Q>,
    pub voltage_bandwidth: Option<Q>,
}

/// A drive network: nodes, springs, wheels and motors, named; names are unique in the scenario.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDrive {
    /// The consist position (from 1) of the vehicle that carries the drive (default 1).
    pub vehicle: Option<Sp<i64>>,
    /// Ready-made axles (docs/models/mechanics.md, "Drive presets"), expanded before the
    /// drive's own elements, which may join them.
    #[serde(default)]
    pub presets: Vec<RawPreset>,
    #[serde(default)]
    pub nodes: Vec<RawNode>,
    #[serde(default)]
    pub springs: Vec<RawSpring>,
    #[serde(default)]
    pub masses: Vec<RawMass>,
    #[serde(default)]
    pub links: Vec<RawLink>,
    #[serde(default)]
    pub wheels: Vec<RawWheel>,
    #[serde(default)]
    pub motors: Vec<RawMotor>,
    /// The vertical wheel-track model of the drive's wheels (dynamic wheel load).
    pub vertical: Option<RawVertical>,
    /// The contact law of this drive's wheels, in place of the scenario's `[contact]` (seed 000
    /// gives each wheelset its own equivalent friction curve).
    pub contact: Option<RawContact>,
}

/// A trailing load for `locodyn curve`: `trailing` (a mass) of one `vehicle` type, or a
/// `consist` as in `[train]`; on a `gradient` and an optional curve `radius`, with the
/// `starting_acceleration` required at the first movement and an optional
/// `rotating_mass_factor` of the trailing load (default: each vehicle's own).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLoadCase {
    pub name: Option<String>,
    pub trailing: Option<Q>,
    pub vehicle: Option<SStr>,
    pub consist: Option<Vec<SStr>>,
    pub gradient: Option<Q>,
    pub radius: Option<Q>,
    pub starting_acceleration: Option<Q>,
    pub rotating_mass_factor: Option<Q>,
}

/// The static traction calculation of `locodyn curve`.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCurveSection {
    /// Highest speed of the curve (default: the traction units' maximum speed, at most 200 km/h).
    pub max_speed: Option<Q>,
    /// Speed step (default 0.5 km/h).
    pub step: Option<Q>,
    /// Speed for the time and distance to reach it.
    pub target_speed: Option<Q>,
    /// Load cases (default: the scenario's train on the gradient at its initial position).
    #[serde(default)]
    pub load_cases: Vec<RawLoadCase>,
}

/// The contact patch by its semi-axes at the reference wheel load.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSemiAxes {
    /// Semi-axis in the rolling direction.
    pub a: Q,
    /// Lateral semi-axis.
    pub b: Q,
}

/// The contact patch by the Hertz geometry.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawHertz {
    pub rolling_radius: Q,
    /// Wheel transverse profile radius (omit for a conical tread).
    pub transverse_radius: Option<Q>,
    pub rail_radius: Q,
}

/// The wheel-rail contact law. `model = "polach"`: `preset` (dry, wet) and any of `mu0`,
/// `a_ratio`, `b` [s/m], `k_a`, `k_s`; the patch as `semi_axes` or `hertz` at
/// `reference_load`, `shear_modulus`, `poisson`, optionally `c11` (otherwise from Kalker's
/// table), `regularisation_speed`. `model = "curve"`: `curve` ("seed000_dry", "seed000_wet") or
/// `points` = [[slip velocity in m/s, mu], ...], with `scale` and `stretch`.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    pub model: SStr,
    pub preset: Option<SStr>,
    pub mu0: Option<Q>,
    pub a_ratio: Option<Q>,
    pub b: Option<Q>,
    pub k_a: Option<Q>,
    pub k_s: Option<Q>,
    pub semi_axes: Option<RawSemiAxes>,
    pub hertz: Option<RawHertz>,
    pub reference_load: Option<Q>,
    pub shear_modulus: Option<Q>,
    pub poisson: Option<Q>,
    pub c11: Option<Q>,
    pub regularisation_speed: Option<Q>,
    pub curve: Option<SStr>,
    pub points: Option<Sp<Vec<[f64; 2]>>>,
    pub scale: Option<Q>,
    pub stretch: Option<Q>,
}

/// Flange lubrication of the leading axle below a curve radius.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawFlangeLubrication {
    pub below_radius: Q,
    pub ratio: Q,
    /// "both" (default: the whole leading wheelset, as seed 000's run) or "outer" (its outer
    /// wheel's contact only).
    pub wheels: Option<SStr>,
    /// Default true; false switches the effect off.
    pub enabled: Option<bool>,
}

/// The rail condition: nominal friction, time windows, zones and per-axle effects.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRail {
    /// Nominal friction level μ0 that the windows' and zones' `mu0` values refer to.
    pub mu0: Option<Q>,
    /// Time windows (ramp default 0 s).
    #[serde(default)]
    pub windows: Vec<RawStretch>,
    /// Zones along the line (ramp default 1 m).
    #[serde(default)]
    pub zones: Vec<RawStretch>,
    /// μ(trailing axles)/μ(leading axle) on straight track (seed 000: 1.22; default 1).
    pub cleaning_ratio: Option<Q>,
    /// The same in curves (seed 000: 1.0; default 1).
    pub cleaning_ratio_in_curves: Option<Q>,
    pub flange_lubrication: Option<RawFlangeLubrication>,
    /// The axles of the first bogie, 1 to n (default 2): in curves its trailing axles run on
    /// lines of their own (`cleaning_ratio_in_curves`), the axles behind keep `cleaning_ratio`.
    pub first_bogie_axles: Option<Sp<i64>>,
}

/// A quantity per axle over curve radius, traction force and speed (or lateral acceleration):
/// `preset` ("seed000_fig6") alone, or `radii`, `traction_forces`, `speeds` or
/// `lateral_accelerations` (each optional), the `unit` of the values and `axles = { "1" = [...],
/// ... }` with the values in the order radius, traction force, speed.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawAxleTable {
    pub preset: Option<SStr>,
    pub radii: Option<Sp<Vec<Q>>>,
    pub traction_forces: Option<Sp<Vec<Q>>>,
    pub speeds: Option<Sp<Vec<Q>>>,
    pub lateral_accelerations: Option<Sp<Vec<Q>>>,
    pub unit: Option<SStr>,
    #[serde(default)]
    pub axles: BTreeMap<String, Sp<Vec<f64>>>,
}

/// The rolling-radius difference r_outer − r_inner over the lateral displacement.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRadiusDifference {
    pub displacements: Sp<Vec<Q>>,
    pub differences: Sp<Vec<Q>>,
}

/// Rolling radii in curves: the lateral displacement table and its conversion (`conicity` or
/// `radius_difference`).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRollingRadii {
    pub enabled: Option<bool>,
    pub lateral_displacement: RawAxleTable,
    pub conicity: Option<Q>,
    pub radius_difference: Option<RawRadiusDifference>,
}

/// Lateral creep from the wheelsets' misalignment angle.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLateralCreep {
    pub enabled: Option<bool>,
    pub misalignment: RawAxleTable,
}

/// The curving effects of seed 000 §4.1 (docs/models/curving.md).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCurving {
    /// e0, half the distance between a wheelset's contact points (default 0.75 m).
    pub contact_half_distance: Option<Q>,
    /// The lag of the traction force the tables are read at (default 0.5 s).
    pub traction_force_lag: Option<Q>,
    /// Eq. 2, the rail speeds under inner and outer wheel (default true).
    pub wheel_speed_difference: Option<bool>,
    pub rolling_radii: Option<RawRollingRadii>,
    pub lateral_creep: Option<RawLateralCreep>,
}

/// A vehicle type.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawVehicle {
    pub mass: Q,
    pub length: Q,
    /// Effective mass factor gamma = (m + m_rot)/m (e.g. 1.06); or give `rotating_mass`.
    pub rotating_mass_factor: Option<Q>,
    /// Equivalent mass of the rotating parts; or give `rotating_mass_factor`.
    pub rotating_mass: Option<Q>,
    pub resistance: Option<RawResistance>,
    pub starting_resistance: Option<RawStartingResistance>,
    pub traction: Option<RawTraction>,
    /// Heights of the body's centre of gravity and of the couplers above the rail: the wheel
    /// loads of this vehicle's drives then follow the load transfer of the longitudinal forces.
    pub load_transfer: Option<RawLoadTransfer>,
}

/// Heights for the load transfer of a vehicle.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLoadTransfer {
    pub centre_of_gravity: Q,
    /// Default: the centre of gravity's (couplers then transfer no load).
    pub couplers: Option<Q>,
}

/// The train: a consist of vehicle types, front first.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawTrain {
    /// Vehicle types front first; "N * type" repeats a type, e.g. ["loco", "40 * wagon"].
    pub consist: Vec<SStr>,
    /// Position of the front on the line at t = 0 (default 0 m).
    pub initial_position: Option<Q>,
    /// Speed at t = 0 (default 0).
    pub initial_speed: Option<Q>,
    /// Curve resistance law: "roeckl" (default), "tbt600", "area" or "none".
    pub curve_resistance: Option<SStr>,
    /// Speed scale of the standstill regularisation of resistances (default 0.01 m/s).
    pub standstill_speed: Option<Q>,
    /// How the couplers' slack stands at the start: "centred" (default), "bunched" (every
    /// coupler at the buff end of its slack) or "stretched" (at the draft end).
    pub initial_slack: Option<SStr>,
    /// A `[couplers]` name: every vehicle gets one longitudinal DOF, coupled by this coupler.
    /// Without it the train is one rigid mass.
    pub coupler: Option<SStr>,
    /// Per-position changes: `{ at = 17, vehicle = "empty" }`, `{ at = "3-5", coupler = "stiff" }`
    /// (vehicles counted from 1 at the front; coupler j joins vehicles j and j + 1).
    #[serde(default)]
    pub positions: Vec<RawPosition>,
}

/// A consist position or range.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RawAt {
    Number(i64),
    Text(String),
}

/// A change at consist positions.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPosition {
    pub at: Sp<RawAt>,
    pub vehicle: Option<SStr>,
    pub coupler: Option<SStr>,
}

/// A coupler with its draft gears: a `preset` ("aar_standard", "russian_sh1", "mt2"), a linear
/// `stiffness`, or `loading` and `unloading` curves as [[stroke, force], ...] beyond the
/// `slack`; `travel` (default: the loading curve's last stroke), `locked_stiffness`,
/// `damping`, `switch_speed`. Keys given with a preset replace the preset's.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCoupler {
    pub preset: Option<SStr>,
    pub stiffness: Option<Q>,
    pub slack: Option<Q>,
    pub travel: Option<Q>,
    pub loading: Option<Sp<Vec<[Q; 2]>>>,
    pub unloading: Option<Sp<Vec<[Q; 2]>>>,
    pub locked_stiffness: Option<Q>,
    pub damping: Option<Q>,
    pub switch_speed: Option<Q>,
}

/// A section of constant gradient from `from` to the next section.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawGradient {
    pub from: Q,
    /// Rise over run, positive uphill: "6 permille", "0.6 %".
    pub value: Q,
}

/// A horizontal curve.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCurve {
    /// Start of the entry transition.
    pub from: Q,
    pub radius: Q,
    /// Length of the arc of full radius.
    pub length: Q,
    pub transition_in: Option<Q>,
    pub transition_out: Option<Q>,
    pub cant: Option<Q>,
    /// "right" (default) or "left", seen in the direction of travel.
    pub direction: Option<SStr>,
}

/// The line.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawTrack {
    #[serde(default)]
    pub gradients: Vec<RawGradient>,
    #[serde(default)]
    pub curves: Vec<RawCurve>,
    /// A generated vertical irregularity of the rails (FRA class PSDs), for the drives' vertical
    /// wheel-track models.
    pub irregularity: Option<RawIrregularity>,
}

/// `class` (FRA 1 to 6), `seed` (default 1), `start` (default 0 m), `length`, `spacing`
/// (default 0.25 m), `min_wavelength` (default 1.524 m), `max_wavelength` (default 304.8 m).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawIrregularity {
    pub class: Sp<i64>,
    pub seed: Option<Sp<i64>>,
    pub start: Option<Q>,
    pub length: Q,
    pub spacing: Option<Q>,
    pub min_wavelength: Option<Q>,
    pub max_wavelength: Option<Q>,
}

/// The vertical wheel-track model of a drive's wheels (per wheel): `sprung_mass` (the share of
/// bogie and car body on the wheel's primary suspension), `unsprung_mass`,
/// `primary_stiffness`, `primary_damping` (default 0), `rail_mass` (effective), `rail_stiffness`
/// (default 5e7 N/m), `rail_damping` (default 2e5 N s/m), `contact_stiffness` (default 1e9 N/m),
/// `contact_damping` (default 1e4 N s/m); the defaults are seed-001 Table 3.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawVertical {
    pub sprung_mass: Q,
    pub unsprung_mass: Q,
    pub primary_stiffness: Q,
    pub primary_damping: Option<Q>,
    pub rail_mass: Q,
    pub rail_stiffness: Option<Q>,
    pub rail_damping: Option<Q>,
    pub contact_stiffness: Option<Q>,
    pub contact_damping: Option<Q>,
}

/// A point of the throttle schedule.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSchedulePoint {
    pub at: Q,
    pub value: Q,
}

/// The driver: throttle over time, linear between points (default full throttle throughout).
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDriver {
    pub throttle: Option<Sp<Vec<RawSchedulePoint>>>,
}

/// A discrete controller. `type = "speed"`: sampled PI cruise control that limits the throttle
/// (`target_speed`, `gain_p`, `gain_i`). `type = "combined_correction"`: the wheel-slip
/// controller of seed 002 and SD1 (`motor`, `speed_node`, `radius`, `reference` = "ground" or
/// a list of wheel names for the smallest circumferential speed, `demand`,
/// `acceleration_threshold`, `slip_threshold`, `filter_time`, `reduction_rate`, `hold_time`,
/// `recovery_rates`; defaults: seed-002 Table 1 and SD1).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawController {
    #[serde(rename = "type")]
    pub kind: SStr,
    pub sample_period: Q,
    pub target_speed: Option<Q>,
    /// Throttle per speed error, e.g. "0.5 1/(m/s)".
    pub gain_p: Option<Q>,
    /// Throttle per integrated speed error, e.g. "0.05 1/m".
    pub gain_i: Option<Q>,
    pub motor: Option<SStr>,
    pub speed_node: Option<SStr>,
    pub radius: Option<Q>,
    pub reference: Option<Sp<RawReference>>,
    pub demand: Option<Q>,
    pub acceleration_threshold: Option<Q>,
    pub slip_threshold: Option<Q>,
    pub filter_time: Option<Q>,
    pub reduction_rate: Option<Q>,
    pub hold_time: Option<Q>,
    pub recovery_rates: Option<Sp<Vec<Q>>>,
    /// The speed sensors' quantisation and noise (combined_correction, vehicle).
    pub sensor: Option<RawSensor>,
    /// `vehicle`: the driver's tractive-force demand over time, linear between points (two
    /// points at one time make a notch step).
    pub force: Option<Sp<Vec<RawSchedulePoint>>>,
    /// `vehicle`: the tractive-effort cap [[speed, force], ...].
    pub max_force: Option<Sp<Vec<[Q; 2]>>>,
    /// `vehicle`: a cap over the front's position on the line [[position, force], ...].
    pub position_force: Option<Sp<Vec<[Q; 2]>>>,
    /// `vehicle`: with `target_speed`, the width below it over which the demand falls to 0
    /// (default 2 km/h).
    pub taper: Option<Q>,
    /// `vehicle`: the axles it commands.
    pub axles: Option<Vec<RawVehicleAxle>>,
    /// `vehicle`: below this speed the axles' slip limits act (default 6 km/h, seed 000).
    pub limit_below: Option<Q>,
    /// `vehicle`: the slip limiter's torque reduction per slip excess, e.g. "20000 N*m*s/m".
    pub slip_gain_p: Option<Q>,
    /// `vehicle`: ... per integrated slip excess, e.g. "200000 N*m/m".
    pub slip_gain_i: Option<Q>,
    /// `slope_seeking`: the test torque's amplitude and frequency, the demodulation time
    /// constant, the desired gradient dμ/dv_s (e.g. "0.05 s/m") and the reference's slew rate.
    pub test_amplitude: Option<Q>,
    pub test_frequency: Option<Q>,
    pub demodulation_time: Option<Q>,
    pub desired_gradient: Option<Q>,
    pub reference_rate: Option<Q>,
    /// `slope_seeking`, `max_adhesion`: the slip-velocity reference's range and start.
    pub min_slip: Option<Q>,
    pub max_slip: Option<Q>,
    pub initial_slip: Option<Q>,
    /// `max_adhesion`: the observer's time constant, the step and period of the search.
    pub observer_time: Option<Q>,
    pub seek_step: Option<Q>,
    pub seek_period: Option<Q>,
}

/// Speed sensors: `pulses_per_revolution` (a pulse count over each sample), `noise` (standard
/// deviation on a circumferential speed), `ground_noise` (on the ground speed), `seed`.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSensor {
    pub pulses_per_revolution: Option<Q>,
    pub noise: Option<Q>,
    pub ground_noise: Option<Q>,
    pub seed: Option<u64>,
}

/// An axle of a vehicle control unit: its `motor`, the wheel `node` and `radius` whose slip it
/// watches, its `share` of the demand (default 1) and its `slip_limit` (none by default).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawVehicleAxle {
    pub motor: SStr,
    pub node: SStr,
    pub radius: Q,
    pub share: Option<Q>,
    pub slip_limit: Option<Q>,
}

/// "ground", or the names of the wheels whose smallest circumferential speed is the reference.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RawReference {
    Ground(String),
    Wheels(Vec<String>),
}

/// The integrator.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    /// "tr_bdf2" (default), "esdirk34", "bdf", "tsit45", or with fixed steps "rk4" and "ros2".
    pub method: Option<SStr>,
    /// The largest step of "rk4" and "ros2" (default 1 ms); every segment between controller
    /// samples and breakpoints is cut into equal steps no longer than it.
    pub step: Option<Q>,
    /// How long "ros2" keeps a Jacobian (default 10 ms; a breakpoint renews it too).
    pub jacobian_interval: Option<Q>,
    /// Whether the fixed-step methods evaluate the right-hand side as code compiled for the
    /// scenario, where its models can be traced (default true; the results are the same to
    /// the bit).
    pub compiled: Option<Sp<bool>>,
    pub rtol: Option<Q>,
    /// Absolute tolerance as a fraction of each state's nominal magnitude.
    pub atol: Option<Q>,
    pub initial_step: Option<Q>,
    pub max_steps: Option<Sp<i64>>,
    /// "given" (default) or "steady".
    pub initialisation: Option<SStr>,
}

/// When the run stops: the first condition reached.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStop {
    pub time: Q,
    /// Distance travelled from the start.
    pub distance: Option<Q>,
    /// Speed reached (from below or above).
    pub speed: Option<Q>,
}

/// What is recorded.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Output interval of the time series (default 0.1 s).
    pub interval: Option<Q>,
    /// Signals to record (default: all).
    pub signals: Option<Vec<SStr>>,
    /// Speeds whose time and distance from the start summary.json reports, e.g. ["20 km/h"].
    pub speeds: Option<Vec<Q>>,
    /// The slip velocity above which an axle is counted as slipping, for the stick-slip
    /// episodes (default 0.5 m/s).
    pub slip_episode_threshold: Option<Q>,
}

/// Thresholds of the design checks: `matching_tolerance` (default 0.1), `corrugation_band`
/// (default ["25 mm", "80 mm"]), `max_contact_pressure` (no default: the pressure check is
/// skipped without it), `max_unbalance` (default 0.5 %).
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawChecks {
    pub matching_tolerance: Option<Q>,
    pub corrugation_band: Option<Sp<Vec<Q>>>,
    pub max_contact_pressure: Option<Q>,
    pub max_unbalance: Option<Q>,
}

/// A locodyn scenario.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    #[serde(default)]
    pub scenario: RawMeta,
    #[serde(default)]
    pub constants: RawConstants,
    /// Named values, used elsewhere as "$name"; one `--set parameters.name=...` changes every use.
    #[serde(default)]
    pub parameters: BTreeMap<String, Q>,
    /// Vehicle types by name.
    pub vehicles: BTreeMap<String, RawVehicle>,
    pub train: RawTrain,
    #[serde(default)]
    pub track: RawTrack,
    #[serde(default)]
    pub rail: RawRail,
    /// Traction in curves: wheel speeds, rolling radii, lateral creep.
    pub curving: Option<RawCurving>,
    /// The wheel-rail contact law of the wheels (and of the `polach_peak` adhesion limit).
    pub contact: Option<RawContact>,
    /// The static traction calculation of `locodyn curve`.
    #[serde(default)]
    pub curve: RawCurveSection,
    /// Drive networks by name; their wheels drive the train through the `[contact]` law.
    #[serde(default)]
    pub drives: BTreeMap<String, RawDrive>,
    /// Motor types by name, used by the drives' motors.
    #[serde(default)]
    pub motor_types: BTreeMap<String, RawMotorType>,
    /// Supplies of the inverters by name.
    #[serde(default)]
    pub supplies: BTreeMap<String, RawSupply>,
    /// Coupler types by name, used by `[train]`.
    #[serde(default)]
    pub couplers: BTreeMap<String, RawCoupler>,
    #[serde(default)]
    pub driver: RawDriver,
    /// Discrete controllers by name.
    #[serde(default)]
    pub controllers: BTreeMap<String, RawController>,
    #[serde(default)]
    pub solver: RawSolver,
    pub stop: RawStop,
    #[serde(default)]
    pub output: RawOutput,
    #[serde(default)]
    pub checks: RawChecks,
}

/// The JSON Schema of the scenario format.
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(RawScenario)).expect("schema serialises")
}
