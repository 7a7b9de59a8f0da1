//! An OpenGL or OpenGL ES context on EGL with no window: Mesa's surfaceless platform where the
//! driver offers it (llvmpipe), else the default display with a 1×1 pbuffer (NVIDIA's EGL).

use crate::{Api, Error};
use khronos_egl as egl;

/// `EGL_PLATFORM_SURFACELESS_MESA`.
const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;

pub(crate) struct Context {
    pub egl: egl::DynamicInstance<egl::EGL1_5>,
    display: egl::Display,
    context: egl::Context,
    surface: Option<egl::Surface>,
}

impl Context {
    pub fn new(api: Api) -> Result<Context, Error> {
        let fail = |what: &str, e: egl::Error| Error::Gl(format!("EGL {what}: {e}"));
        // SAFETY: loads the system's libEGL.so.1; the instance lives as long as the context.
        let egl = unsafe { egl::DynamicInstance::<egl::EGL1_5>::load_required() }.map_err(|e| {
            Error::Gl(format!(
                "cannot load libEGL.so.1 (Debian: libegl1 libegl-mesa0): {e}"
            ))
        })?;
        let client = egl
            .query_string(None, egl::EXTENSIONS)
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // SAFETY: the surfaceless platform takes no native display.
        let display = if client.contains("EGL_MESA_platform_surfaceless") {
            unsafe {
                egl.get_platform_display(
                    PLATFORM_SURFACELESS_MESA,
                    egl::DEFAULT_DISPLAY,
                    &[egl::ATTRIB_NONE],
                )
            }
            .map_err(|e| fail("surfaceless display", e))?
        } else {
            // SAFETY: the default display of the EGL implementation.
            unsafe { egl.get_display(egl::DEFAULT_DISPLAY) }
                .ok_or_else(|| Error::Gl("EGL: no default display".into()))?
        };
        {
            // One process-wide count of the contexts on the display, under which it is
            // initialised and terminated (EGL does not count: one host's eglTerminate would end
            // another's display mid-use, as tests running in parallel threads showed).
            let mut users = DISPLAY_USERS.lock().unwrap_or_else(|p| p.into_inner());
            egl.initialize(display).map_err(|e| fail("initialize", e))?;
            *users += 1;
        }
        let (api_enum, renderable, version) = match api {
            Api::Gl45 => (egl::OPENGL_API, egl::OPENGL_BIT, (4, 5)),
            Api::Gles31 => (egl::OPENGL_ES_API, egl::OPENGL_ES3_BIT, (3, 1)),
            Api::Gles30 => (egl::OPENGL_ES_API, egl::OPENGL_ES3_BIT, (3, 0)),
        };
        egl.bind_api(api_enum).map_err(|e| fail("bind API", e))?;
        let config = egl
            .choose_first_config(
                display,
                &[
                    egl::RENDERABLE_TYPE,
                    renderable,
                    egl::SURFACE_TYPE,
                    egl::PBUFFER_BIT,
                    egl::NONE,
                ],
            )
            .map_err(|e| fail("choose config", e))?
            .ok_or_else(|| Error::Gl(format!("EGL: no config for {}", api.name())))?;
        let mut attributes = vec![
            egl::CONTEXT_MAJOR_VERSION,
            version.0,
            egl::CONTEXT_MINOR_VERSION,
            version.1,
        ];
        if api == Api::Gl45 {
            attributes.extend([
                egl::CONTEXT_OPENGL_PROFILE_MASK,
                egl::CONTEXT_OPENGL_CORE_PROFILE_BIT,
            ]);
        }
        attributes.extend([egl::CONTEXT_OPENGL_DEBUG, egl::TRUE as i32, egl::NONE]);
        let context = egl
            .create_context(display, config, None, &attributes)
            .map_err(|e| fail(&format!("create a {} context", api.name()), e))?;
        let surfaceless = egl
            .query_string(Some(display), egl::EXTENSIONS)
            .is_ok_and(|s| s.to_string_lossy().contains("EGL_KHR_surfaceless_context"));
        let surface = if surfaceless {
            None
        } else {
            Some(
                egl.create_pbuffer_surface(
                    display,
                    config,
                    &[egl::WIDTH, 1, egl::HEIGHT, 1, egl::NONE],
                )
                .map_err(|e| fail("pbuffer", e))?,
            )
        };
        egl.make_current(display, surface, surface, Some(context))
            .map_err(|e| fail("make current", e))?;
        Ok(Context {
            egl,
            display,
            context,
            surface,
        })
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        let _ = self.egl.make_current(self.display, None, None, None);
        let _ = self.egl.destroy_context(self.display, self.context);
        if let Some(s) = self.surface {
            let _ = self.egl.destroy_surface(self.display, s);
        }
        let mut users = DISPLAY_USERS.lock().unwrap_or_else(|p| p.into_inner());
        *users = users.saturating_sub(1);
        if *users == 0 {
            let _ = self.egl.terminate(self.display);
        }
    }
}

/// Contexts alive on the EGL display (see `Context::new`). One that fails after initialising
/// leaves its count: the display then stays initialised, which costs nothing.
static DISPLAY_USERS: std::sync::Mutex<usize> = std::sync::Mutex::new(0);
