//! The camera's view basis, view matrices, projections and pixel rays.

use super::{Camera, DepthConvention, FarPlane, Handedness, ZRange};
use glam::dcamera::{lh, rh};
use glam::{DMat4, DVec3, DVec4, Mat4};

impl Camera {
    /// The default `up`: world +Y.
    pub const DEFAULT_UP: [f64; 3] = [0.0, 1.0, 0.0];

    /// `far` when a scene leaves it out: this many times `near`.
    pub const DEFAULT_FAR_OVER_NEAR: f64 = 1000.0;

    /// The far plane of [`FarPlane::Finite`] conventions: `far`, or
    /// [`Camera::DEFAULT_FAR_OVER_NEAR`] × `near` when it is `None`.
    pub fn far_plane(&self) -> f64 {
        self.far.unwrap_or(Self::DEFAULT_FAR_OVER_NEAR * self.near)
    }

    /// The unit view axes in world space: (right, up, forward). As glam's right-handed
    /// `look_at`: forward = normalize(look_at − position), right = normalize(forward × up),
    /// up = right × forward.
    pub fn basis(&self) -> [[f64; 3]; 3] {
        let (s, u, f) = self.axes();
        [s.to_array(), u.to_array(), f.to_array()]
    }

    pub(super) fn axes(&self) -> (DVec3, DVec3, DVec3) {
        let eye = DVec3::from(self.position);
        let f = (DVec3::from(self.look_at) - eye).normalize();
        let s = f.cross(DVec3::from(self.up).normalize()).normalize();
        let u = s.cross(f);
        (s, u, f)
    }

    /// World → view, x right, y up; left-handed: +z forward, right-handed: −z forward. The
    /// right-handed matrix equals glam's `dcamera::rh::view::look_at_mat4` (with `up`
    /// normalised); the left-handed one is it with row 2 negated (glam's left-handed
    /// `look_at` assumes a left-handed world and would mirror x).
    pub fn view_matrix(&self, handedness: Handedness) -> DMat4 {
        let (s, u, f) = self.axes();
        let eye = DVec3::from(self.position);
        let z = match handedness {
            Handedness::Left => f,
            Handedness::Right => -f,
        };
        DMat4::from_cols(
            DVec4::new(s.x, u.x, z.x, 0.0),
            DVec4::new(s.y, u.y, z.y, 0.0),
            DVec4::new(s.z, u.z, z.z, 0.0),
            DVec4::new(-eye.dot(s), -eye.dot(u), -eye.dot(z), 1.0),
        )
    }

    /// The perspective projection of a `size` image in `conv`, clip depth [0, 1], aspect
    /// W / H (1 if either side is 0). Built with glam's `dcamera::{lh, rh}::proj::directx`
    /// constructors: `perspective` (finite), `perspective_infinite`,
    /// `perspective_infinite_reverse`, and for reversed Z with a finite far plane
    /// `perspective(fov, aspect, far, near)` (near and far swapped, which maps near → 1 and
    /// far → 0; glam has no dedicated constructor).
    pub fn projection_f64(&self, size: [u32; 2], conv: DepthConvention) -> DMat4 {
        let fov = self.fov_y_degrees.to_radians();
        let aspect = aspect(size);
        let (near, far) = (self.near, self.far_plane());
        match (conv.handedness, conv.z, conv.far) {
            (Handedness::Left, ZRange::Standard, FarPlane::Finite) => {
                lh::proj::directx::perspective(fov, aspect, near, far)
            }
            (Handedness::Left, ZRange::Standard, FarPlane::Infinite) => {
                lh::proj::directx::perspective_infinite(fov, aspect, near)
            }
            (Handedness::Left, ZRange::Reversed, FarPlane::Finite) => {
                lh::proj::directx::perspective(fov, aspect, far, near)
            }
            (Handedness::Left, ZRange::Reversed, FarPlane::Infinite) => {
                lh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
            (Handedness::Right, ZRange::Standard, FarPlane::Finite) => {
                rh::proj::directx::perspective(fov, aspect, near, far)
            }
            (Handedness::Right, ZRange::Standard, FarPlane::Infinite) => {
                rh::proj::directx::perspective_infinite(fov, aspect, near)
            }
            (Handedness::Right, ZRange::Reversed, FarPlane::Finite) => {
                rh::proj::directx::perspective(fov, aspect, far, near)
            }
            (Handedness::Right, ZRange::Reversed, FarPlane::Infinite) => {
                rh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
        }
    }

    /// [`Camera::projection_f64`] with each element rounded to f32. (glam's f32
    /// constructors, which compute in f32, can differ from it in the last bit.)
    pub fn projection(&self, size: [u32; 2], conv: DepthConvention) -> Mat4 {
        self.projection_f64(size, conv).as_mat4()
    }

    /// The primary ray of pixel (x, y) of a `size` image through the pixel's centre:
    /// (origin, direction) in world space. The direction's forward component is one (its
    /// view-space form is (ndc_x / P00, ndc_y / P11, 1)), so a hit's t is its view depth.
    /// The same in every convention.
    pub fn pixel_ray(&self, size: [u32; 2], pixel: [u32; 2]) -> ([f64; 3], [f64; 3]) {
        let rays = PixelRays::new(self, size);
        (self.position, rays.dir(pixel[0], pixel[1]).to_array())
    }
}

/// W / H, or 1 for an empty image.
fn aspect(size: [u32; 2]) -> f64 {
    if size[0] == 0 || size[1] == 0 {
        1.0
    } else {
        f64::from(size[0]) / f64::from(size[1])
    }
}

/// What generating primary rays needs, computed once per image.
#[derive(Clone, Copy, Debug)]
pub(super) struct PixelRays {
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    /// 1 / P00 and 1 / P11 of the projection (the same in every convention).
    tan_half: [f64; 2],
    size: [f64; 2],
}

impl PixelRays {
    pub(super) fn new(camera: &Camera, size: [u32; 2]) -> PixelRays {
        let (right, up, forward) = camera.axes();
        // x and y scales are built the same way by every glam constructor used above.
        let p = lh::proj::directx::perspective_infinite(
            camera.fov_y_degrees.to_radians(),
            aspect(size),
            camera.near,
        );
        PixelRays {
            right,
            up,
            forward,
            tan_half: [1.0 / p.x_axis.x, 1.0 / p.y_axis.y],
            size: [f64::from(size[0].max(1)), f64::from(size[1].max(1))],
        }
    }

    /// World-space direction through the centre of pixel (x, y), forward component one.
    pub(super) fn dir(&self, x: u32, y: u32) -> DVec3 {
        let ndc_x = 2.0 * (f64::from(x) + 0.5) / self.size[0] - 1.0;
        let ndc_y = 1.0 - 2.0 * (f64::from(y) + 0.5) / self.size[1];
        self.right * (ndc_x * self.tan_half[0])
            + self.up * (ndc_y * self.tan_half[1])
            + self.forward
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: [1.0, 2.0, 3.0],
            look_at: [-0.5, 0.25, -1.0],
            up: [0.0, 2.0, 0.1],
            fov_y_degrees: 50.0,
            near: 0.1,
            far: None,
        }
    }

    #[test]
    fn right_handed_view_is_glams_look_at() {
        let c = camera();
        let glam = rh::view::look_at_mat4(
            DVec3::from(c.position),
            DVec3::from(c.look_at),
            DVec3::from(c.up).normalize(),
        );
        assert_eq!(c.view_matrix(Handedness::Right), glam);
    }

    #[test]
    fn left_handed_view_negates_z_only() {
        let c = camera();
        let (l, r) = (
            c.view_matrix(Handedness::Left),
            c.view_matrix(Handedness::Right),
        );
        assert_eq!(l.row(0), r.row(0));
        assert_eq!(l.row(1), r.row(1));
        assert_eq!(l.row(2), -r.row(2));
        assert_eq!(l.row(3), r.row(3));
        // The look-at point is straight ahead at +z in left-handed view space.
        let v = l.transform_point3(DVec3::from(c.look_at));
        assert!(v.x.abs() < 1e-12 && v.y.abs() < 1e-12 && v.z > 0.0, "{v}");
    }

    #[test]
    fn default_far_is_a_thousand_near() {
        let mut c = camera();
        assert_eq!(c.far_plane(), 100.0);
        c.far = Some(7.0);
        assert_eq!(c.far_plane(), 7.0);
    }

    #[test]
    fn centre_ray_of_an_odd_image_is_the_view_axis() {
        let c = camera();
        let (o, d) = c.pixel_ray([5, 3], [2, 1]);
        assert_eq!(o, c.position);
        let f = c.basis()[2];
        for i in 0..3 {
            assert!((d[i] - f[i]).abs() < 1e-15, "{d:?} vs {f:?}");
        }
    }
}
