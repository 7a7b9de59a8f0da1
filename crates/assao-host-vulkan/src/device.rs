//! The Vulkan device: instance (with the Khronos validation layer when asked), the first
//! physical device with a compute queue, memory, buffers, images and one-shot submission.

use crate::Error;
use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::Mutex;

/// Messages the validation layer reported (warnings and errors), for the caller to check.
static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    let text = if data.is_null() || (*data).p_message.is_null() {
        "(no message)".to_owned()
    } else {
        CStr::from_ptr((*data).p_message)
            .to_string_lossy()
            .into_owned()
    };
    if severity.intersects(
        vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
            | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
    ) {
        MESSAGES
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(text);
    }
    vk::FALSE
}

/// Takes the validation messages reported so far.
pub fn take_validation_messages() -> Vec<String> {
    std::mem::take(&mut *MESSAGES.lock().unwrap_or_else(|p| p.into_inner()))
}

const VALIDATION: &CStr = c"VK_LAYER_KHRONOS_validation";

pub(crate) struct Device {
    _entry: ash::Entry,
    pub instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pool: vk::CommandPool,
    memory: vk::PhysicalDeviceMemoryProperties,
    pub limits: vk::PhysicalDeviceLimits,
    pub name: String,
    pub driver: String,
}

pub(crate) struct Buffer {
    pub buffer: vk::Buffer,
    pub memory: vk::DeviceMemory,
    pub size: u64,
}

pub(crate) struct Image {
    pub image: vk::Image,
    pub memory: vk::DeviceMemory,
}

impl Device {
    pub fn new(validation: bool) -> Result<Device, Error> {
        // SAFETY: loading the system's Vulkan loader; every call below follows the Vulkan
        // specification's valid-usage rules for the objects this struct owns.
        unsafe {
            let entry = ash::Entry::load().map_err(|e| Error::Vulkan(format!("loader: {e}")))?;
            let layers = entry.enumerate_instance_layer_properties()?;
            let has_layer = layers
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION));
            if validation && !has_layer {
                return Err(Error::Vulkan(
                    "the Khronos validation layer (Debian: vulkan-validationlayers) is not installed"
                        .into(),
                ));
            }
            let app = vk::ApplicationInfo::default()
                .application_name(c"assao-host-vulkan")
                .api_version(vk::API_VERSION_1_3);
            let layer_names = [VALIDATION.as_ptr()];
            let extensions = [ash::ext::debug_utils::NAME.as_ptr()];
            let mut info = vk::InstanceCreateInfo::default().application_info(&app);
            if validation {
                info = info
                    .enabled_layer_names(&layer_names)
                    .enabled_extension_names(&extensions);
            }
            let instance = entry.create_instance(&info, None)?;
            let debug = if validation {
                let utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
                let messenger = utils.create_debug_utils_messenger(
                    &vk::DebugUtilsMessengerCreateInfoEXT::default()
                        .message_severity(
                            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                        )
                        .message_type(
                            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                                | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL,
                        )
                        .pfn_user_callback(Some(on_message)),
                    None,
                )?;
                Some((utils, messenger))
            } else {
                None
            };
            let (physical, family) = instance
                .enumerate_physical_devices()?
                .into_iter()
                .find_map(|p| {
                    instance
                        .get_physical_device_queue_family_properties(p)
                        .iter()
                        .position(|q| q.queue_flags.contains(vk::QueueFlags::COMPUTE))
                        .map(|f| (p, f as u32))
                })
                .ok_or_else(|| Error::Vulkan("no Vulkan device with a compute queue".into()))?;
            let props = instance.get_physical_device_properties(physical);
            let mut driver_props = vk::PhysicalDeviceDriverProperties::default();
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver_props);
            instance.get_physical_device_properties2(physical, &mut props2);
            let name = props
                .device_name_as_c_str()
                .map_or("?".into(), |n| n.to_string_lossy().into_owned());
            let driver = format!(
                "{} {}",
                driver_props
                    .driver_name_as_c_str()
                    .map_or("?".into(), |n| n.to_string_lossy().into_owned()),
                driver_props
                    .driver_info_as_c_str()
                    .map_or("?".into(), |n| n.to_string_lossy().into_owned())
            );
            let priorities = [1.0];
            let queues = [vk::DeviceQueueCreateInfo::default()
                .queue_family_index(family)
                .queue_priorities(&priorities)];
            // naga's HLSL indexes its sampler heap with a value read from a buffer; the
            // fragment path draws with dynamic rendering (Vulkan 1.3).
            let supported = instance.get_physical_device_features(physical);
            let mut supported13 = vk::PhysicalDeviceVulkan13Features::default();
            let mut query = vk::PhysicalDeviceFeatures2::default().push_next(&mut supported13);
            instance.get_physical_device_features2(physical, &mut query);
            let dynamic_rendering = supported13.dynamic_rendering == vk::TRUE;
            // The fragment path's adaptive passes add to the load counter from fragments.
            let features = vk::PhysicalDeviceFeatures::default()
                .shader_sampled_image_array_dynamic_indexing(
                    supported.shader_sampled_image_array_dynamic_indexing == vk::TRUE,
                )
                .fragment_stores_and_atomics(supported.fragment_stores_and_atomics == vk::TRUE);
            let mut features13 =
                vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(dynamic_rendering);
            let device = instance.create_device(
                physical,
                &vk::DeviceCreateInfo::default()
                    .queue_create_infos(&queues)
                    .enabled_features(&features)
                    .push_next(&mut features13),
                None,
            )?;
            let queue = device.get_device_queue(family, 0);
            let pool = device.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(family)
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )?;
            let memory = instance.get_physical_device_memory_properties(physical);
            Ok(Device {
                _entry: entry,
                instance,
                debug,
                device,
                queue,
                pool,
                memory,
                limits: props.limits,
                name,
                driver,
            })
        }
    }

    fn memory_type(&self, bits: u32, flags: vk::MemoryPropertyFlags) -> Result<u32, Error> {
        (0..self.memory.memory_type_count)
            .find(|&i| {
                bits & (1 << i) != 0
                    && self.memory.memory_types[i as usize]
                        .property_flags
                        .contains(flags)
            })
            .ok_or_else(|| Error::Vulkan(format!("no memory type with {flags:?}")))
    }

    /// A host-visible, coherent buffer.
    pub fn buffer(&self, size: u64, usage: vk::BufferUsageFlags) -> Result<Buffer, Error> {
        // SAFETY: plain object creation with valid create infos.
        unsafe {
            let buffer = self.device.create_buffer(
                &vk::BufferCreateInfo::default()
                    .size(size.max(4))
                    .usage(usage)
                    .sharing_mode(vk::SharingMode::EXCLUSIVE),
                None,
            )?;
            let req = self.device.get_buffer_memory_requirements(buffer);
            let memory = self.device.allocate_memory(
                &vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(self.memory_type(
                        req.memory_type_bits,
                        vk::MemoryPropertyFlags::HOST_VISIBLE
                            | vk::MemoryPropertyFlags::HOST_COHERENT,
                    )?),
                None,
            )?;
            self.device.bind_buffer_memory(buffer, memory, 0)?;
            Ok(Buffer {
                buffer,
                memory,
                size,
            })
        }
    }

    pub fn write(&self, b: &Buffer, offset: u64, bytes: &[u8]) -> Result<(), Error> {
        assert!(
            offset + bytes.len() as u64 <= b.size,
            "write within the buffer"
        );
        // SAFETY: the memory is host-visible and coherent, mapped for the copy only, and the
        // range lies inside the buffer (asserted).
        unsafe {
            let p = self.device.map_memory(
                b.memory,
                offset,
                bytes.len() as u64,
                vk::MemoryMapFlags::empty(),
            )?;
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), p.cast::<u8>(), bytes.len());
            self.device.unmap_memory(b.memory);
        }
        Ok(())
    }

    pub fn read(&self, b: &Buffer) -> Result<Vec<u8>, Error> {
        let mut out = vec![0; b.size as usize];
        // SAFETY: as in `write`, for the whole buffer.
        unsafe {
            let p = self
                .device
                .map_memory(b.memory, 0, b.size, vk::MemoryMapFlags::empty())?;
            std::ptr::copy_nonoverlapping(p.cast::<u8>(), out.as_mut_ptr(), out.len());
            self.device.unmap_memory(b.memory);
        }
        Ok(out)
    }

    /// A device-local 2D (array) image.
    pub fn image(
        &self,
        format: vk::Format,
        size: [u32; 2],
        layers: u32,
        levels: u32,
        usage: vk::ImageUsageFlags,
    ) -> Result<Image, Error> {
        // SAFETY: plain object creation with valid create infos.
        unsafe {
            let image = self.device.create_image(
                &vk::ImageCreateInfo::default()
                    .image_type(vk::ImageType::TYPE_2D)
                    .format(format)
                    .extent(vk::Extent3D {
                        width: size[0],
                        height: size[1],
                        depth: 1,
                    })
                    .mip_levels(levels)
                    .array_layers(layers)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .tiling(vk::ImageTiling::OPTIMAL)
                    .usage(usage)
                    .sharing_mode(vk::SharingMode::EXCLUSIVE)
                    .initial_layout(vk::ImageLayout::UNDEFINED),
                None,
            )?;
            let req = self.device.get_image_memory_requirements(image);
            let memory = self.device.allocate_memory(
                &vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(
                        self.memory_type(
                            req.memory_type_bits,
                            vk::MemoryPropertyFlags::DEVICE_LOCAL,
                        )
                        .or_else(|_| {
                            self.memory_type(req.memory_type_bits, vk::MemoryPropertyFlags::empty())
                        })?,
                    ),
                None,
            )?;
            self.device.bind_image_memory(image, memory, 0)?;
            Ok(Image { image, memory })
        }
    }

    /// Records with `f` into a fresh command buffer, submits it and waits for it.
    pub fn submit(&self, f: impl FnOnce(vk::CommandBuffer)) -> Result<(), Error> {
        // SAFETY: the command buffer is allocated, recorded, submitted and waited for here,
        // and freed only after the fence signalled.
        unsafe {
            let cmd = self.device.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(self.pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            )?[0];
            self.device.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
            f(cmd);
            self.device.end_command_buffer(cmd)?;
            let fence = self
                .device
                .create_fence(&vk::FenceCreateInfo::default(), None)?;
            let cmds = [cmd];
            self.device.queue_submit(
                self.queue,
                &[vk::SubmitInfo::default().command_buffers(&cmds)],
                fence,
            )?;
            let waited = self.device.wait_for_fences(&[fence], true, u64::MAX);
            self.device.destroy_fence(fence, None);
            self.device.free_command_buffers(self.pool, &cmds);
            waited?;
        }
        Ok(())
    }

    pub fn destroy_buffer(&self, b: Buffer) {
        // SAFETY: called only after the work using it completed (`submit` waits).
        unsafe {
            self.device.destroy_buffer(b.buffer, None);
            self.device.free_memory(b.memory, None);
        }
    }

    pub fn destroy_image(&self, i: Image) {
        // SAFETY: as `destroy_buffer`.
        unsafe {
            self.device.destroy_image(i.image, None);
            self.device.free_memory(i.memory, None);
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every object created from the device was destroyed by its owner first
        // (`Host` drops its pipelines before the device).
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_command_pool(self.pool, None);
            self.device.destroy_device(None);
            if let Some((utils, messenger)) = self.debug.take() {
                utils.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
