//! The shading point that the estimators light.

use crate::scene::SurfaceHit;
use glam::Vec3;
use veach_bsdf::Bsdf;
use veach_lights::{GlossyLobe, ShadingPoint};
use veach_sampling::Frame;

/// A surface point ready to be lit: position, normals oriented toward the viewer, BSDF.
#[derive(Clone, Copy, Debug)]
pub struct ShadingContext {
    /// The point.
    pub p: Vec3,
    /// Geometric normal, flipped to the side of `wo`.
    pub ng: Vec3,
    /// Shading frame; `frame.n` is on the same side as `ng`.
    pub frame: Frame,
    /// Direction toward the viewer (world space, unit).
    pub wo: Vec3,
    /// The BSDF, in `frame`'s local coordinates.
    pub bsdf: Bsdf,
}

impl ShadingContext {
    /// The context for a ray hit seen along `-wo`. Surfaces reflect on both sides: the normals
    /// are flipped toward the viewer, so a plate lit from behind is dark only because its
    /// lights are behind it.
    #[inline]
    pub fn new(hit: &SurfaceHit, wo: Vec3, bsdf: Bsdf, ns: Vec3) -> Self {
        let ng = if hit.ng.dot(wo) < 0.0 {
            -hit.ng
        } else {
            hit.ng
        };
        let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
        ShadingContext {
            p: hit.p,
            ng,
            frame: Frame::from_normal(ns),
            wo,
            bsdf,
        }
    }

    /// `wo` in the local shading frame.
    #[inline]
    pub fn wo_local(&self) -> Vec3 {
        self.frame.to_local(self.wo)
    }

    /// False where no direct light can be reflected toward `wo`: the viewer is below the
    /// shading or the geometric surface (a shading normal bent away from the camera).
    #[inline]
    pub fn sees_viewer(&self) -> bool {
        !(self.wo_local().z <= 0.0 || self.wo.dot(self.ng) <= 0.0)
    }

    /// `f(wo, wi) |cos θi|` for a world-space `wi`, zero unless `wi` leaves on the viewer's
    /// side of both the geometric and the shading surface (no light leaks through shading
    /// normals). Returns it with `wi` in local coordinates.
    #[inline]
    pub fn f_cos(&self, wi: Vec3) -> (Vec3, Vec3) {
        let wi_local = self.frame.to_local(wi);
        if wi.dot(self.ng) <= 0.0 {
            return (Vec3::ZERO, wi_local);
        }
        (
            self.bsdf.eval(self.wo_local(), wi_local) * wi_local.z.max(0.0),
            wi_local,
        )
    }

    /// The BRDF's glossy lobe as the BSDF-aware light BVH bounds it ([`GlossyLobe::ward`]):
    /// `Some` for a Ward BRDF with a specular part seen from above the shading surface, `None`
    /// otherwise (Lambert, GGX: the plain importance).
    #[inline]
    pub fn light_lobe(&self) -> Option<GlossyLobe> {
        match &self.bsdf {
            Bsdf::Ward(w) => {
                GlossyLobe::ward(self.wo, self.frame.n, w.rho_d(), w.rho_s(), w.alpha())
            }
            _ => None,
        }
    }

    /// The receiver as the lights see it (position and geometric normal).
    #[inline]
    pub fn shading_point(&self) -> ShadingPoint {
        ShadingPoint {
            p: self.p,
            n: self.ng,
        }
    }
}
