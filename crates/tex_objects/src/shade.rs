//! Properties of an object (the paper's: colour, Phong diffuse and specular weights,
//! translucency) and the Phong shading of a hit. A texture object modifies these; with no
//! texture an object answers its defaults.

use crate::quadric::{dot, normalise};
use crate::ObjectError;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Properties {
    /// Linear RGB in [0, 1].
    pub color: [f64; 3],
    /// Phong weights: ambient, diffuse, specular in [0, 1]; `shininess` the exponent.
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub shininess: f64,
    /// 0 opaque .. 1 fully transparent.
    pub translucency: f64,
}

impl Default for Properties {
    fn default() -> Self {
        Properties {
            color: [0.8, 0.8, 0.8],
            ambient: 0.15,
            diffuse: 0.75,
            specular: 0.25,
            shininess: 32.0,
            translucency: 0.0,
        }
    }
}

impl Properties {
    pub fn validate(&self) -> Result<(), ObjectError> {
        for (what, x) in [
            ("color.r", self.color[0]),
            ("color.g", self.color[1]),
            ("color.b", self.color[2]),
            ("ambient", self.ambient),
            ("diffuse", self.diffuse),
            ("specular", self.specular),
            ("translucency", self.translucency),
        ] {
            if !(0.0..=1.0).contains(&x) {
                return Err(ObjectError::Weight(what, x));
            }
        }
        if !(self.shininess >= 1.0 && self.shininess <= 1024.0) {
            return Err(ObjectError::NotPositive("shininess (1..=1024)", self.shininess));
        }
        Ok(())
    }
}

/// One directional light (towards the light, world coordinates) and the eye at the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub direction: [f64; 3],
}

impl Default for Light {
    fn default() -> Self {
        Light { direction: normalise([-0.4, 0.6, -0.7]) }
    }
}

/// Phong at world point `p` with outward normal `n`: the normal is turned towards the eye
/// first (an object seen from inside shows its inner wall lit as a wall). Returns linear RGB,
/// each channel in [0, 1].
pub fn phong(props: &Properties, light: &Light, p: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let v = normalise(p.map(|x| -x));
    let mut n = normalise(n);
    if dot(n, v) < 0.0 {
        n = n.map(|x| -x);
    }
    let l = normalise(light.direction);
    let diff = dot(n, l).max(0.0);
    let r = [0, 1, 2].map(|a| 2.0 * dot(n, l) * n[a] - l[a]);
    let spec = if diff > 0.0 { dot(r, v).max(0.0).powf(props.shininess) } else { 0.0 };
    props.color.map(|c| (c * (props.ambient + props.diffuse * diff) + props.specular * spec).clamp(0.0, 1.0))
}
