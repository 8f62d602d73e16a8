//! Track irregularity from the FRA (American) PSDs by spectral representation.
//!
//! One-sided PSDs (reference §6; S in cm²/(rad/m), Ω in rad/m, k = 0.25):
//!
//! ```text
//! vertical profile  S_v(Ω) = k A_v Ω_c² / (Ω² (Ω² + Ω_c²))
//! alignment         S_a(Ω) = k A_a Ω_c² / (Ω² (Ω² + Ω_c²))
//! cross-level       S_c(Ω) = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²))
//! ```
//!
//! A record of length L at spacing Δx is the sum z(x) = Σ_k sqrt(2 G(Ω_k) ΔΩ) cos(Ω_k x + φ_k)
//! over the lines Ω_k = k ΔΩ, ΔΩ = 2π/L, inside the band, with phases φ_k uniform on [0, 2π)
//! from a seeded generator (SplitMix64), synthesised by one inverse real FFT. On this grid the
//! lines are orthogonal, so the record's variance is exactly Σ G(Ω_k) ΔΩ, the midpoint rule of
//! ∫ G dΩ over the generated band [Ω_first − ΔΩ/2, Ω_last + ΔΩ/2].

use realfft::RealFftPlanner;

/// Parameters of an FRA track class (reference §6, table; A in cm²·rad/m, Ω in rad/m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FraClass {
    pub a_v: f64,
    pub a_a: f64,
    pub omega_s: f64,
    pub omega_c: f64,
}

/// Classes 1-6.
pub const FRA_CLASSES: [FraClass; 6] = [
    FraClass {
        a_v: 1.2107,
        a_a: 3.3634,
        omega_s: 0.6046,
        omega_c: 0.8245,
    },
    FraClass {
        a_v: 1.0181,
        a_a: 1.2107,
        omega_s: 0.9308,
        omega_c: 0.8245,
    },
    FraClass {
        a_v: 0.6816,
        a_a: 0.4128,
        omega_s: 0.8520,
        omega_c: 0.8245,
    },
    FraClass {
        a_v: 0.5376,
        a_a: 0.3027,
        omega_s: 1.1312,
        omega_c: 0.8245,
    },
    FraClass {
        a_v: 0.2095,
        a_a: 0.0762,
        omega_s: 0.8209,
        omega_c: 0.8245,
    },
    FraClass {
        a_v: 0.0339,
        a_a: 0.0339,
        omega_s: 0.4380,
        omega_c: 0.8245,
    },
];

const K: f64 = 0.25;
/// cm² to m².
const CM2: f64 = 1e-4;

/// The three irregularities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Vertical,
    Alignment,
    CrossLevel,
}

impl FraClass {
    /// One-sided PSD [m²/(rad/m)] at Ω [rad/m].
    pub fn psd(&self, kind: Kind, omega: f64) -> f64 {
        let (o2, c2, s2) = (omega * omega, self.omega_c.powi(2), self.omega_s.powi(2));
        CM2 * match kind {
            Kind::Vertical => K * self.a_v * c2 / (o2 * (o2 + c2)),
            Kind::Alignment => K * self.a_a * c2 / (o2 * (o2 + c2)),
            Kind::CrossLevel => 4.0 * K * self.a_v * c2 / ((o2 + c2) * (o2 + s2)),
        }
    }

    /// ∫ G dΩ over [w1, w2] in closed form \[m²\] (reference §6).
    pub fn variance(&self, kind: Kind, w1: f64, w2: f64) -> f64 {
        let c = self.omega_c;
        CM2 * match kind {
            Kind::Vertical | Kind::Alignment => {
                let a = if kind == Kind::Vertical {
                    self.a_v
                } else {
                    self.a_a
                };
                K * a * ((1.0 / w1 - 1.0 / w2) - ((w2 / c).atan() - (w1 / c).atan()) / c)
            }
            Kind::CrossLevel => {
                let s = self.omega_s;
                if (s - c).abs() < 1e-9 {
                    // Equal corners: ∫ dΩ/(Ω² + c²)² in closed form.
                    let f = |w: f64| (w / (w * w + c * c) + (w / c).atan() / c) / (2.0 * c * c);
                    4.0 * K * self.a_v * c * c * (f(w2) - f(w1))
                } else {
                    let h = |w: f64| ((w / c).atan() / c - (w / s).atan() / s) / (s * s - c * c);
                    4.0 * K * self.a_v * c * c * (h(w2) - h(w1))
                }
            }
        }
    }
}

/// A generated record.
#[derive(Clone, Debug, PartialEq)]
pub struct Irregularity {
    pub x_m: Vec<f64>,
    pub vertical_m: Vec<f64>,
    pub alignment_m: Vec<f64>,
    pub cross_level_m: Vec<f64>,
    /// The band actually generated [rad/m]: (Ω_first − ΔΩ/2, Ω_last + ΔΩ/2).
    pub band_rad_per_m: (f64, f64),
}

/// Why a record cannot be generated.
#[derive(Clone, Debug, PartialEq)]
pub enum IrregularityError {
    /// The record is shorter than the longest wavelength, or the band holds no line.
    EmptyBand,
    /// The spacing does not resolve the shortest wavelength (Nyquist).
    SpacingTooCoarse,
    /// The record would have more than [`MAX_SAMPLES`] samples (its length over its spacing).
    TooManySamples(f64),
    BadArguments,
}

/// The most samples a record takes: 4 194 304, 1049 km at the default spacing of 0.25 m. Its
/// three profiles and positions then take 128 MB; a length or spacing mistyped by a few
/// orders of magnitude would otherwise ask for gigabytes (1e5 km at 0.25 m: 13 GB) or more
/// than there is.
pub const MAX_SAMPLES: usize = 1 << 22;

impl std::fmt::Display for IrregularityError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IrregularityError::EmptyBand => write!(
                f,
                "the record must be at least as long as the longest wavelength of the band"
            ),
            IrregularityError::SpacingTooCoarse => {
                write!(f, "the spacing must be below half the shortest wavelength")
            }
            IrregularityError::TooManySamples(n) => write!(
                f,
                "the record's length over its spacing is {n:.3e} samples, more than the \
                 {MAX_SAMPLES} a record takes: shorten it or widen the spacing"
            ),
            IrregularityError::BadArguments => write!(
                f,
                "length, spacing and wavelengths must be positive, the band ordered"
            ),
        }
    }
}

/// Generates a record of `length_m` at `spacing_m` over wavelengths [λ_min, λ_max].
pub fn generate(
    class: FraClass,
    length_m: f64,
    spacing_m: f64,
    min_wavelength_m: f64,
    max_wavelength_m: f64,
    seed: u64,
) -> Result<Irregularity, IrregularityError> {
    if !(length_m > 0.0
        && spacing_m > 0.0
        && min_wavelength_m > 0.0
        && max_wavelength_m > min_wavelength_m)
    {
        return Err(IrregularityError::BadArguments);
    }
    if spacing_m >= 0.5 * min_wavelength_m {
        return Err(IrregularityError::SpacingTooCoarse);
    }
    let samples = (length_m / spacing_m).round();
    if samples > MAX_SAMPLES as f64 {
        return Err(IrregularityError::TooManySamples(samples));
    }
    let n = samples as usize;
    let big_l = n as f64 * spacing_m;
    let dw = 2.0 * std::f64::consts::PI / big_l;
    let (w_lo, w_hi) = (
        2.0 * std::f64::consts::PI / max_wavelength_m,
        2.0 * std::f64::consts::PI / min_wavelength_m,
    );
    let k_first = (w_lo / dw).ceil() as usize;
    // A record of fewer than four samples has no line below the Nyquist one.
    let k_last = ((w_hi / dw).floor() as usize).min((n / 2).saturating_sub(1));
    // The record must hold the longest wavelength, or its band would silently start higher.
    if dw > w_lo * (1.0 + 1e-12) || k_first == 0 || k_first > k_last {
        return Err(IrregularityError::EmptyBand);
    }
    let mut rng = crate::rng::SplitMix64(seed);
    let mut planner = RealFftPlanner::<f64>::new();
    let ifft = planner.plan_fft_inverse(n);
    let mut make = |kind: Kind| -> Vec<f64> {
        let mut spec = ifft.make_input_vec();
        for (k, line) in spec.iter_mut().enumerate().take(k_last + 1).skip(k_first) {
            let w = k as f64 * dw;
            let amp = (2.0 * class.psd(kind, w) * dw).sqrt();
            let phi = 2.0 * std::f64::consts::PI * rng.next_unit();
            // x_n = amp cos(Ω_k x_n + φ): realfft's unnormalised c2r adds the conjugate half
            // of the spectrum, so line k holds amp e^{iφ}/2.
            *line =
                realfft::num_complex::Complex::new(0.5 * amp * phi.cos(), 0.5 * amp * phi.sin());
        }
        let mut out = ifft.make_output_vec();
        ifft.process(&mut spec, &mut out)
            .expect("buffer lengths from the plan");
        out
    };
    let vertical_m = make(Kind::Vertical);
    let alignment_m = make(Kind::Alignment);
    let cross_level_m = make(Kind::CrossLevel);
    Ok(Irregularity {
        x_m: (0..n).map(|i| i as f64 * spacing_m).collect(),
        vertical_m,
        alignment_m,
        cross_level_m,
        band_rad_per_m: ((k_first as f64 - 0.5) * dw, (k_last as f64 + 0.5) * dw),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(v: &[f64]) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    }

    /// Reference §6: class 5 over 1.524-304.8 m has σ = 15.63, 9.43, 4.40 mm.
    #[test]
    fn closed_form_variances_of_class_5() {
        let c = FRA_CLASSES[4];
        let (w1, w2) = (
            2.0 * std::f64::consts::PI / 304.8,
            2.0 * std::f64::consts::PI / 1.524,
        );
        assert!((c.variance(Kind::Vertical, w1, w2).sqrt() * 1e3 - 15.628).abs() < 2e-3);
        assert!((c.variance(Kind::Alignment, w1, w2).sqrt() * 1e3 - 9.425).abs() < 2e-3);
        assert!((c.variance(Kind::CrossLevel, w1, w2).sqrt() * 1e3 - 4.403).abs() < 2e-3);
    }

    /// The record's sample variance equals the closed-form integral over the generated band
    /// (to the midpoint rule's error), and the band is the asked one to within a line.
    #[test]
    fn sample_variance_matches_the_psd_integral() {
        let c = FRA_CLASSES[4];
        let r = generate(c, 5000.0, 0.25, 1.524, 304.8, 1).unwrap();
        let (b1, b2) = r.band_rad_per_m;
        for (kind, rec) in [
            (Kind::Vertical, &r.vertical_m),
            (Kind::Alignment, &r.alignment_m),
            (Kind::CrossLevel, &r.cross_level_m),
        ] {
            let want = c.variance(kind, b1, b2).sqrt();
            let got = rms(rec);
            assert!(
                (got - want).abs() < 0.01 * want,
                "{kind:?}: {got} vs {want}"
            );
        }
        // Against the reference's 15.63 mm (band 1.524-304.8 m exactly): within 3 %.
        assert!(
            (rms(&r.vertical_m) * 1e3 - 15.63).abs() < 0.03 * 15.63,
            "{}",
            rms(&r.vertical_m)
        );
        // The same seed gives the same record; another seed another one.
        let r2 = generate(c, 5000.0, 0.25, 1.524, 304.8, 1).unwrap();
        assert_eq!(r.vertical_m, r2.vertical_m);
        let r3 = generate(c, 5000.0, 0.25, 1.524, 304.8, 2).unwrap();
        assert_ne!(r.vertical_m, r3.vertical_m);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let c = FRA_CLASSES[4];
        assert_eq!(
            generate(c, 100.0, 0.25, 1.524, 304.8, 1),
            Err(IrregularityError::EmptyBand)
        );
        assert_eq!(
            generate(c, 5000.0, 1.0, 1.524, 304.8, 1),
            Err(IrregularityError::SpacingTooCoarse)
        );
        // A record shorter than two samples (once an overflow in the band's last line).
        assert_eq!(
            generate(c, 0.1, 0.25, 1.524, 304.8, 1),
            Err(IrregularityError::EmptyBand)
        );
        assert_eq!(
            generate(c, -1.0, 0.25, 1.524, 304.8, 1),
            Err(IrregularityError::BadArguments)
        );
    }

    /// A mistyped length or spacing is an error at once, not gigabytes: 1e8 m at 0.25 m (a
    /// "2 km" typed as "100000 km" asked for 13 GB), 2 km at 1 nm, and one sample too many.
    #[test]
    fn a_record_of_too_many_samples_is_an_error() {
        let c = FRA_CLASSES[4];
        for (length_m, spacing_m) in [(1e8, 0.25), (2000.0, 1e-9), (1e300, 1e-300)] {
            assert!(matches!(
                generate(c, length_m, spacing_m, 1.524, 304.8, 1),
                Err(IrregularityError::TooManySamples(_))
            ));
        }
        let spacing_m = 0.25;
        let limit_m = MAX_SAMPLES as f64 * spacing_m;
        assert_eq!(
            generate(c, limit_m + spacing_m, spacing_m, 1.524, 304.8, 1),
            Err(IrregularityError::TooManySamples(MAX_SAMPLES as f64 + 1.0))
        );
        let longest = generate(c, limit_m, spacing_m, 1.524, 304.8, 1).expect("at the limit");
        assert_eq!(longest.vertical_m.len(), MAX_SAMPLES);
    }
}
