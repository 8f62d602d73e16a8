//! Physical quantities with units, as engineers write them in papers.
//!
//! A scenario value is either a bare number (taken as SI) or a string such as `"37.4 kN/mm"`,
//! `"5 MN*m/rad"`, `"60 km/h"`, `"1000 kg*m^2"` or `"27 permille"`. [`parse_quantity`] turns the
//! string into an SI value and its [`Dim`] (exponents of metre, kilogram, second, ampere and
//! radian); [`Expect::check`] compares the dimension with what a field expects.
//!
//! Grammar (whitespace between a number and its unit is optional):
//! ```text
//! quantity := number unit?
//! unit     := term (('*' | '·' | ' ' | '/') term)*        left-associative: N*s/m = (N*s)/m
//! term     := factor ('^' integer)?
//! factor   := prefix? symbol | '1' | '(' unit ')'
//! ```
//! The radian is kept as a dimension of its own, so that a torsional stiffness must be given per
//! radian (`N*m/rad`) and a frequency in Hz is never taken for an angular speed in rad/s.
//! `t` is the tonne, `h` the hour, `H` the henry; symbols are case-sensitive.

use std::fmt;

/// Exponents of the base dimensions: length, mass, time, electric current, plane angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    pub length: i8,
    pub mass: i8,
    pub time: i8,
    pub current: i8,
    pub angle: i8,
}

impl Dim {
    pub const fn new(length: i8, mass: i8, time: i8, current: i8, angle: i8) -> Self {
        Dim {
            length,
            mass,
            time,
            current,
            angle,
        }
    }
    pub const NONE: Dim = Dim::new(0, 0, 0, 0, 0);
    pub const LENGTH: Dim = Dim::new(1, 0, 0, 0, 0);
    pub const MASS: Dim = Dim::new(0, 1, 0, 0, 0);
    pub const TIME: Dim = Dim::new(0, 0, 1, 0, 0);
    pub const SPEED: Dim = Dim::new(1, 0, -1, 0, 0);
    pub const ACCELERATION: Dim = Dim::new(1, 0, -2, 0, 0);
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0, 0);
    pub const POWER: Dim = Dim::new(2, 1, -3, 0, 0);
    pub const ENERGY: Dim = Dim::new(2, 1, -2, 0, 0);
    /// Force per speed, the B coefficient of Davis' formula (N s/m).
    pub const FORCE_PER_SPEED: Dim = Dim::new(0, 1, -1, 0, 0);
    /// Force per speed squared, the C coefficient of Davis' formula (N s^2/m^2).
    pub const FORCE_PER_SPEED2: Dim = Dim::new(-1, 1, 0, 0, 0);
    pub const FREQUENCY: Dim = Dim::new(0, 0, -1, 0, 0);
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 0, 1);
    pub const STIFFNESS: Dim = Dim::new(0, 1, -2, 0, 0);
    pub const TORSIONAL_STIFFNESS: Dim = Dim::new(2, 1, -2, 0, -1);
    pub const TORQUE: Dim = Dim::new(2, 1, -2, 0, 0);
    pub const INERTIA: Dim = Dim::new(2, 1, 0, 0, 0);
    pub const ANGULAR_SPEED: Dim = Dim::new(0, 0, -1, 0, 1);
    pub const VOLTAGE: Dim = Dim::new(2, 1, -3, -1, 0);

    fn mul(self, o: Dim) -> Dim {
        Dim::new(
            self.length + o.length,
            self.mass + o.mass,
            self.time + o.time,
            self.current + o.current,
            self.angle + o.angle,
        )
    }
    fn powi(self, p: i8) -> Dim {
        Dim::new(
            self.length * p,
            self.mass * p,
            self.time * p,
            self.current * p,
            self.angle * p,
        )
    }
    fn inv(self) -> Dim {
        self.powi(-1)
    }
}

impl fmt::Display for Dim {
    /// Writes the dimension in SI base units, e.g. `kg*m/s^2`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts = [
            ("kg", self.mass),
            ("m", self.length),
            ("s", self.time),
            ("A", self.current),
            ("rad", self.angle),
        ];
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (sym, e) in parts {
            let item = |e: i8| {
                if e == 1 {
                    sym.to_string()
                } else {
                    format!("{sym}^{e}")
                }
            };
            if e > 0 {
                num.push(item(e));
            } else if e < 0 {
                den.push(item(-e));
            }
        }
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        match den.len() {
            0 => write!(f, "{n}"),
            1 => write!(f, "{n}/{}", den[0]),
            _ => write!(f, "{n}/({})", den.join("*")),
        }
    }
}

/// What a field expects: its dimension and the SI unit to name in messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Expect {
    pub dim: Dim,
    /// The SI unit in which the model receives the value, e.g. `"N*m/rad"`.
    pub si_unit: &'static str,
    /// What the quantity is, e.g. `"force"`.
    pub what: &'static str,
}

macro_rules! expect_consts {
    ($($name:ident = $dim:expr, $unit:literal, $what:literal;)*) => {
        impl Expect { $(pub const $name: Expect = Expect { dim: $dim, si_unit: $unit, what: $what };)* }
    };
}

expect_consts! {
    RATIO = Dim::NONE, "1", "dimensionless number";
    GRADIENT = Dim::NONE, "1 (rise over run; write \"6 permille\" or \"0.6 %\")", "gradient";
    LENGTH = Dim::LENGTH, "m", "length";
    ANGLE = Dim::ANGLE, "rad", "angle";
    MASS = Dim::MASS, "kg", "mass";
    TIME = Dim::TIME, "s", "time";
    SPEED = Dim::SPEED, "m/s", "speed";
    ACCELERATION = Dim::ACCELERATION, "m/s^2", "acceleration";
    FORCE = Dim::FORCE, "N", "force";
    POWER = Dim::POWER, "W", "power";
    FORCE_PER_SPEED = Dim::FORCE_PER_SPEED, "N*s/m", "force per speed";
    FORCE_PER_SPEED2 = Dim::FORCE_PER_SPEED2, "N*s^2/m^2", "force per speed squared";
    FREQUENCY = Dim::FREQUENCY, "Hz", "frequency";
    STIFFNESS = Dim::STIFFNESS, "N/m", "stiffness";
    TORSIONAL_STIFFNESS = Dim::TORSIONAL_STIFFNESS, "N*m/rad", "torsional stiffness";
    TORQUE = Dim::TORQUE, "N*m", "torque";
    INERTIA = Dim::INERTIA, "kg*m^2", "moment of inertia";
    ANGULAR_SPEED = Dim::ANGULAR_SPEED, "rad/s", "angular speed";
    VOLTAGE = Dim::VOLTAGE, "V", "voltage";
    CURRENT = Dim::new(0, 0, 0, 1, 0), "A", "electric current";
    RESISTANCE = Dim::new(2, 1, -3, -2, 0), "Ohm", "resistance";
    INDUCTANCE = Dim::new(2, 1, -2, -2, 0), "H", "inductance";
    MAGNETIC_FLUX = Dim::new(2, 1, -2, -1, 0), "Wb", "magnetic flux";
    CAPACITANCE = Dim::new(-2, -1, 4, 2, 0), "F", "capacitance";
    TORQUE_RATE = Dim::new(2, 1, -3, 0, 0), "N*m/s", "torque rate";
    PRESSURE = Dim::new(-1, 1, -2, 0, 0), "Pa", "pressure";
}

impl Expect {
    /// Parses a value for this field: a bare number is taken in SI (as in a scenario file),
    /// anything else must carry a unit of the expected dimension.
    pub fn parse(&self, text: &str) -> Result<f64, UnitError> {
        let q = parse_quantity(text)?;
        if split_number(text.trim()).is_some_and(|(_, rest)| rest.trim().is_empty()) {
            return Ok(q.value);
        }
        self.check(q)
    }

    /// Checks a parsed quantity against this expectation and returns its SI value.
    pub fn check(&self, q: Quantity) -> Result<f64, UnitError> {
        if q.dim == self.dim {
            Ok(q.value)
        } else {
            Err(UnitError::WrongDimension {
                expected: *self,
                found: q.dim,
            })
        }
    }

    /// Why a value of this field is outside the positive numbers (with `allow_zero`, the
    /// non-negative ones): "must be > 0, found -3 m", in SI units, without a unit for a
    /// dimensionless value; None for a value inside.
    pub fn sign_violation(&self, value: f64, allow_zero: bool) -> Option<String> {
        if value > 0.0 || (allow_zero && value == 0.0) {
            return None;
        }
        let bound = if allow_zero { "≥ 0" } else { "> 0" };
        let unit = if self.dim == Dim::NONE {
            String::new()
        } else {
            format!(" {}", self.si_unit)
        };
        Some(format!("must be {bound}, found {value}{unit}"))
    }
}

/// A value in SI units with its dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    pub value: f64,
    pub dim: Dim,
}

/// Why a quantity string could not be used.
#[derive(Clone, Debug, PartialEq)]
pub enum UnitError {
    /// The text does not start with a number.
    NoNumber,
    /// A unit symbol is not in the table.
    UnknownUnit {
        symbol: String,
        suggestion: Option<&'static str>,
    },
    /// The unit expression is malformed.
    Syntax(String),
    /// The unit has another dimension than the field expects.
    WrongDimension { expected: Expect, found: Dim },
    /// The number is not finite.
    NotFinite,
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnitError::NoNumber => write!(f, "expected a number, optionally followed by a unit"),
            UnitError::UnknownUnit { symbol, suggestion } => {
                write!(f, "unknown unit `{symbol}`")?;
                if let Some(s) = suggestion {
                    write!(f, " (did you mean `{s}`?)")?;
                }
                Ok(())
            }
            UnitError::Syntax(m) => write!(f, "malformed unit: {m}"),
            UnitError::WrongDimension { expected, found } => write!(
                f,
                "expected a {} in {} (dimension {}), found a value of dimension {}",
                expected.what, expected.si_unit, expected.dim, found
            ),
            UnitError::NotFinite => write!(f, "the value is not a finite number"),
        }
    }
}

impl std::error::Error for UnitError {}

struct UnitDef {
    symbol: &'static str,
    scale: f64,
    dim: Dim,
    prefixable: bool,
}

const fn u(symbol: &'static str, scale: f64, dim: Dim, prefixable: bool) -> UnitDef {
    UnitDef {
        symbol,
        scale,
        dim,
        prefixable,
    }
}

const PI: f64 = std::f64::consts::PI;
const LBF_N: f64 = 4.448_221_615_260_5;

/// The curated unit table. Values are exact definitions (NIST SP 811 for the non-SI units).
const UNITS: &[UnitDef] = &[
    u("m", 1.0, Dim::LENGTH, true),
    u("g", 1e-3, Dim::MASS, true),
    u("t", 1e3, Dim::MASS, false),
    u("tonne", 1e3, Dim::MASS, false),
    u("s", 1.0, Dim::TIME, true),
    u("min", 60.0, Dim::TIME, false),
    u("h", 3600.0, Dim::TIME, false),
    u("A", 1.0, Dim::new(0, 0, 0, 1, 0), true),
    u("rad", 1.0, Dim::ANGLE, true),
    u("deg", PI / 180.0, Dim::ANGLE, false),
    u("°", PI / 180.0, Dim::ANGLE, false),
    u("rev", 2.0 * PI, Dim::ANGLE, false),
    u("rpm", 2.0 * PI / 60.0, Dim::ANGULAR_SPEED, false),
    u("Hz", 1.0, Dim::FREQUENCY, true),
    u("N", 1.0, Dim::FORCE, true),
    u("J", 1.0, Dim::ENERGY, true),
    u("Wh", 3600.0, Dim::ENERGY, true),
    u("W", 1.0, Dim::POWER, true),
    u("Pa", 1.0, Dim::new(-1, 1, -2, 0, 0), true),
    u("bar", 1e5, Dim::new(-1, 1, -2, 0, 0), false),
    u("V", 1.0, Dim::VOLTAGE, true),
    u("Ohm", 1.0, Dim::new(2, 1, -3, -2, 0), true),
    u("Ω", 1.0, Dim::new(2, 1, -3, -2, 0), true),
    u("H", 1.0, Dim::new(2, 1, -2, -2, 0), true),
    u("Wb", 1.0, Dim::new(2, 1, -2, -1, 0), true),
    u("F", 1.0, Dim::new(-2, -1, 4, 2, 0), true),
    u("%", 1e-2, Dim::NONE, false),
    u("permille", 1e-3, Dim::NONE, false),
    u("‰", 1e-3, Dim::NONE, false),
    u("in", 0.0254, Dim::LENGTH, false),
    u("ft", 0.3048, Dim::LENGTH, false),
    u("mi", 1609.344, Dim::LENGTH, false),
    u("mph", 0.44704, Dim::SPEED, false),
    u("lb", 0.453_592_37, Dim::MASS, false),
    u("lbf", LBF_N, Dim::FORCE, false),
    u("kip", 1e3 * LBF_N, Dim::FORCE, false),
    u("kgf", 9.80665, Dim::FORCE, false),
];

const PREFIXES: &[(&str, f64)] = &[
    ("T", 1e12),
    ("G", 1e9),
    ("M", 1e6),
    ("k", 1e3),
    ("d", 1e-1),
    ("c", 1e-2),
    ("m", 1e-3),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("n", 1e-9),
    ("p", 1e-12),
];

/// Looks a symbol up: an exact entry first, then a prefix on a prefixable unit.
fn lookup(symbol: &str) -> Option<(f64, Dim)> {
    if let Some(d) = UNITS.iter().find(|d| d.symbol == symbol) {
        return Some((d.scale, d.dim));
    }
    for (p, f) in PREFIXES {
        if let Some(rest) = symbol.strip_prefix(p) {
            if let Some(d) = UNITS.iter().find(|d| d.prefixable && d.symbol == rest) {
                return Some((f * d.scale, d.dim));
            }
        }
    }
    None
}

/// Parses a quantity string such as `"37.4 kN/mm"` into SI.
pub fn parse_quantity(text: &str) -> Result<Quantity, UnitError> {
    let s = text.trim();
    let (number, rest) = split_number(s).ok_or(UnitError::NoNumber)?;
    let value: f64 = number.parse().map_err(|_| UnitError::NoNumber)?;
    let rest = rest.trim();
    let (scale, dim) = if rest.is_empty() {
        (1.0, Dim::NONE)
    } else {
        parse_unit(rest)?
    };
    let value = value * scale;
    if !value.is_finite() {
        return Err(UnitError::NotFinite);
    }
    Ok(Quantity { value, dim })
}

/// Parses a unit expression alone, e.g. `"kN/mm"`, into its SI scale and dimension.
pub fn parse_unit(text: &str) -> Result<(f64, Dim), UnitError> {
    let tokens = tokenize(text)?;
    let mut p = UnitParser { tokens, pos: 0 };
    let r = p.expr()?;
    if p.pos != p.tokens.len() {
        return Err(UnitError::Syntax(format!(
            "unexpected `{}`",
            p.tokens[p.pos].describe()
        )));
    }
    Ok(r)
}

/// Splits the leading decimal number (sign, digits, fraction, exponent) from the rest.
fn split_number(s: &str) -> Option<(&str, &str)> {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let start_digits = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    if i < b.len() && b[i] == b'.' {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
    }
    let mantissa = &s[start_digits..i];
    if mantissa.is_empty() || mantissa == "." {
        return None;
    }
    // An exponent only when digits follow, so that "5 e" or "3 em" is not eaten.
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let k = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > k {
            i = j;
        }
    }
    Some((&s[..i], &s[i..]))
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Sym(String),
    One,
    Mul,
    Div,
    Pow(i8),
    Open,
    Close,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Sym(s) => s.clone(),
            Tok::One => "1".into(),
            Tok::Mul => "*".into(),
            Tok::Div => "/".into(),
            Tok::Pow(e) => format!("^{e}"),
            Tok::Open => "(".into(),
            Tok::Close => ")".into(),
        }
    }
}

fn is_symbol_char(c: char) -> bool {
    c.is_alphabetic() || matches!(c, '%' | '‰' | '°' | 'Ω' | 'µ' | 'μ' | '_')
}

fn tokenize(text: &str) -> Result<Vec<Tok>, UnitError> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    let mut pending_space = false;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            pending_space = true;
            i += 1;
            continue;
        }
        let starts_operand = is_symbol_char(c) || c == '(' || c == '1';
        if pending_space && starts_operand {
            // "N m" means N*m: a space between two operands multiplies.
            if matches!(
                out.last(),
                Some(Tok::Sym(_) | Tok::One | Tok::Close | Tok::Pow(_))
            ) {
                out.push(Tok::Mul);
            }
        }
        pending_space = false;
        match c {
            '*' | '·' | '⋅' => {
                out.push(Tok::Mul);
                i += 1;
            }
            '/' => {
                out.push(Tok::Div);
                i += 1;
            }
            '(' => {
                out.push(Tok::Open);
                i += 1;
            }
            ')' => {
                out.push(Tok::Close);
                i += 1;
            }
            '^' | '²' | '³' => {
                let e: i8 = if c == '²' {
                    i += 1;
                    2
                } else if c == '³' {
                    i += 1;
                    3
                } else {
                    i += 1;
                    while i < chars.len() && chars[i] == ' ' {
                        i += 1;
                    }
                    let start = i;
                    if i < chars.len() && (chars[i] == '-' || chars[i] == '+') {
                        i += 1;
                    }
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                    let txt: String = chars[start..i].iter().collect();
                    txt.parse().map_err(|_| {
                        UnitError::Syntax("`^` must be followed by an integer exponent".into())
                    })?
                };
                out.push(Tok::Pow(e));
            }
            '1' => {
                out.push(Tok::One);
                i += 1;
            }
            c if is_symbol_char(c) => {
                let start = i;
                while i < chars.len() && is_symbol_char(chars[i]) {
                    i += 1;
                }
                out.push(Tok::Sym(chars[start..i].iter().collect()));
            }
            other => return Err(UnitError::Syntax(format!("unexpected character `{other}`"))),
        }
    }
    Ok(out)
}

struct UnitParser {
    tokens: Vec<Tok>,
    pos: usize,
}

impl UnitParser {
    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.pos)
    }

    fn expr(&mut self) -> Result<(f64, Dim), UnitError> {
        let (mut scale, mut dim) = self.term()?;
        while let Some(t) = self.peek() {
            match t {
                Tok::Mul => {
                    self.pos += 1;
                    let (s, d) = self.term()?;
                    scale *= s;
                    dim = dim.mul(d);
                }
                Tok::Div => {
                    self.pos += 1;
                    let (s, d) = self.term()?;
                    scale /= s;
                    dim = dim.mul(d.inv());
                }
                _ => break,
            }
        }
        Ok((scale, dim))
    }

    fn term(&mut self) -> Result<(f64, Dim), UnitError> {
        let (scale, dim) = self.factor()?;
        if let Some(Tok::Pow(e)) = self.peek() {
            let e = *e;
            self.pos += 1;
            return Ok((scale.powi(e as i32), dim.powi(e)));
        }
        Ok((scale, dim))
    }

    fn factor(&mut self) -> Result<(f64, Dim), UnitError> {
        match self.tokens.get(self.pos).cloned() {
            Some(Tok::Sym(s)) => {
                self.pos += 1;
                lookup(&s).ok_or_else(|| UnitError::UnknownUnit {
                    suggestion: suggest_unit(&s),
                    symbol: s,
                })
            }
            Some(Tok::One) => {
                self.pos += 1;
                Ok((1.0, Dim::NONE))
            }
            Some(Tok::Open) => {
                self.pos += 1;
                let r = self.expr()?;
                if self.peek() != Some(&Tok::Close) {
                    return Err(UnitError::Syntax("missing `)`".into()));
                }
                self.pos += 1;
                Ok(r)
            }
            Some(t) => Err(UnitError::Syntax(format!(
                "expected a unit symbol, found `{}`",
                t.describe()
            ))),
            None => Err(UnitError::Syntax(
                "expected a unit symbol at the end".into(),
            )),
        }
    }
}

fn suggest_unit(symbol: &str) -> Option<&'static str> {
    let aliases: &[(&str, &str)] = &[
        ("kmh", "km/h"),
        ("kph", "km/h"),
        ("sec", "s"),
        ("ohm", "Ohm"),
        ("hz", "Hz"),
        ("kw", "kW"),
        ("KW", "kW"),
        ("Kn", "kN"),
        ("KN", "kN"),
        ("mm2", "mm^2"),
        ("m2", "m^2"),
        ("degree", "deg"),
        ("degrees", "deg"),
        ("per_mille", "permille"),
        ("promille", "permille"),
        ("tons", "t"),
        ("ton", "t (tonne)"),
    ];
    if let Some((_, s)) = aliases.iter().find(|(a, _)| *a == symbol) {
        return Some(s);
    }
    crate::text::nearest(symbol, UNITS.iter().map(|d| d.symbol), 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn si(text: &str, e: Expect) -> f64 {
        e.check(parse_quantity(text).unwrap()).unwrap()
    }

    #[test]
    fn a_sign_violation_names_the_bound_and_the_si_value() {
        assert_eq!(Expect::LENGTH.sign_violation(6e-3, false), None);
        assert_eq!(Expect::LENGTH.sign_violation(0.0, true), None);
        assert_eq!(
            Expect::LENGTH.sign_violation(0.0, false).as_deref(),
            Some("must be > 0, found 0 m")
        );
        assert_eq!(
            Expect::RATIO.sign_violation(-0.3, true).as_deref(),
            Some("must be ≥ 0, found -0.3")
        );
        assert!(Expect::FORCE.sign_violation(f64::NAN, true).is_some());
    }

    #[test]
    fn paper_notations() {
        assert_relative_eq!(si("37.4 kN/mm", Expect::STIFFNESS), 37.4e6);
        assert_relative_eq!(si("5 MN*m/rad", Expect::TORSIONAL_STIFFNESS), 5e6);
        assert_relative_eq!(si("5 MN m/rad", Expect::TORSIONAL_STIFFNESS), 5e6);
        assert_relative_eq!(si("5 MN·m/rad", Expect::TORSIONAL_STIFFNESS), 5e6);
        assert_relative_eq!(si("60 km/h", Expect::SPEED), 60.0 / 3.6);
        assert_relative_eq!(si("584 t", Expect::MASS), 584e3);
        assert_relative_eq!(si("1000 kg*m^2", Expect::INERTIA), 1000.0);
        assert_relative_eq!(si("1000 kg m²", Expect::INERTIA), 1000.0);
        assert_relative_eq!(si("27 permille", Expect::GRADIENT), 0.027);
        assert_relative_eq!(si("27 ‰", Expect::GRADIENT), 0.027);
        assert_relative_eq!(si("2.7 %", Expect::GRADIENT), 0.027);
        assert_relative_eq!(si("15 kV", Expect::VOLTAGE), 15e3);
        assert_relative_eq!(si("6 N*s^2/m^2", Expect::FORCE_PER_SPEED2), 6.0);
        assert_relative_eq!(si("30 N/(m/s)", Expect::FORCE_PER_SPEED), 30.0);
        assert_relative_eq!(si("0.6 m/s^2", Expect::ACCELERATION), 0.6);
        assert_relative_eq!(si("1e-3 s", Expect::TIME), 1e-3);
        assert_relative_eq!(si("3000rpm", Expect::ANGULAR_SPEED), 100.0 * PI);
        assert_relative_eq!(si("50 Hz", Expect::FREQUENCY), 50.0);
        assert_relative_eq!(si("1 1/s", Expect::FREQUENCY), 1.0);
        assert_relative_eq!(si("100 mm", Expect::LENGTH), 0.1);
        assert_relative_eq!(si("-3.5", Expect::RATIO), -3.5);
        assert_relative_eq!(si("4 MW", Expect::POWER), 4e6);
        assert_relative_eq!(si("304 kip", Expect::FORCE), 304e3 * LBF_N);
        assert_relative_eq!(si("2 min", Expect::TIME), 120.0);
        assert_relative_eq!(si("1 mi/h", Expect::SPEED), 0.44704);
    }

    #[test]
    fn bare_numbers_are_si_of_the_expected_dimension() {
        assert_eq!(Expect::SPEED.parse("0.22"), Ok(0.22));
        assert_eq!(Expect::SPEED.parse(" 1e-2 "), Ok(0.01));
        assert!(Expect::SPEED.parse("0.22 %").is_err());
        assert_relative_eq!(Expect::SPEED.parse("36 km/h").unwrap(), 10.0);
    }

    #[test]
    fn dimension_mismatch_is_an_error() {
        let q = parse_quantity("5 MN*m").unwrap();
        let e = Expect::TORSIONAL_STIFFNESS.check(q).unwrap_err();
        assert!(e.to_string().contains("N*m/rad"), "{e}");
        // A frequency is never an angular speed.
        assert!(Expect::ANGULAR_SPEED
            .check(parse_quantity("50 Hz").unwrap())
            .is_err());
        assert!(Expect::SPEED
            .check(parse_quantity("60 km").unwrap())
            .is_err());
    }

    #[test]
    fn malformed_units_are_errors() {
        for bad in [
            "",
            "kN",
            "5 kN/",
            "5 (kN",
            "5 kN)",
            "5 m^x",
            "5 furlong",
            "5 kN**m",
            "nan",
            "5 $",
        ] {
            assert!(parse_quantity(bad).is_err(), "{bad:?} should fail");
        }
        match parse_quantity("60 kmh") {
            Err(UnitError::UnknownUnit { suggestion, .. }) => assert_eq!(suggestion, Some("km/h")),
            other => panic!("{other:?}"),
        }
        assert_eq!(parse_quantity("1e999 m"), Err(UnitError::NotFinite));
    }

    #[test]
    fn display_of_dimensions() {
        assert_eq!(Dim::FORCE.to_string(), "kg*m/s^2");
        assert_eq!(Dim::TORSIONAL_STIFFNESS.to_string(), "kg*m^2/(s^2*rad)");
        assert_eq!(Dim::NONE.to_string(), "1");
    }
}
