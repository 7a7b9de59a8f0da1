# Sourced by scripts/test and scripts/main: installs the Debian packages a command needs when
# they are missing (as root, with apt-get), and sets the environment the GPU code runs in.
# Usage: ensure_packages PACKAGE...   (spirv-tools, glslang-tools, mesa-vulkan-drivers,
# vulkan-validationlayers, or any Debian package by name)

have_package_files() {
    case "$1" in
        spirv-tools) command -v spirv-val >/dev/null 2>&1 ;;
        glslang-tools) command -v glslangValidator >/dev/null 2>&1 ;;
        mesa-vulkan-drivers) compgen -G "/usr/share/vulkan/icd.d/lvp_icd.*.json" >/dev/null ;;
        vulkan-validationlayers) [ -e /usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json ] ;;
        *) dpkg -s "$1" >/dev/null 2>&1 ;;
    esac
}

ensure_packages() {
    local need=() p
    for p in "$@"; do
        have_package_files "$p" || need+=("$p")
    done
    if ((${#need[@]})); then
        if [ "$(id -u)" -ne 0 ]; then
            echo "error: missing Debian packages: ${need[*]} (run as root, or: sudo apt-get install ${need[*]})" >&2
            exit 1
        fi
        echo "installing ${need[*]}"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
    fi
    for p in "$@"; do
        have_package_files "$p" || { echo "error: $p is still missing after install" >&2; exit 1; }
    done
}

# wgpu: Vulkan only (no GL probing); Mesa's EGL warns without a runtime directory.
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
