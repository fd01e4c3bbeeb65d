"""Offscreen rendering of the head with pyrender: one OpenGL context and scene per clip.

Platform. pyrender draws through PyOpenGL, which picks its platform from ``PYOPENGL_PLATFORM``
when OpenGL is first imported, so this module sets it before importing pyrender: an existing
value is respected; otherwise ``egl`` (Mesa's EGL on its software rasteriser, llvmpipe, needs no
display) when a quick ctypes probe can create an EGL OpenGL context, else ``osmesa``, with a
warning in the log. Import this module before anything else imports OpenGL.

Axes (see :mod:`renderer.head`): y up, z towards the viewer, x to the viewer's right; the camera
looks down -z at the face. A researcher's own mesh (:mod:`renderer.mesh`) is placed in the same
frame, so it turns the same way. A motion row's rotation ``rx, rz, ry`` (degrees) is applied as
``R = Rx @ Rz @ Ry`` about the pivot, in the right-handed sense about each axis, so:

- ``rx > 0`` pitches the head down (a nod down: the nose moves down in the image);
- ``ry > 0`` turns the nose towards +x, the image's right (the head's own left); ``ry < 0``
  turns it to the image's left, which is the participant's left (the viewer of the video);
- ``rz > 0`` rolls the top of the head towards -x, the image's left.

Translations ``tx, ty, tz`` (millimetres) move head and neck together along the same axes, and
only when :attr:`RenderSettings.translations` is set (the study rendered rotations only).
"""

import ctypes
import ctypes.util
import logging
import os
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from renderer.head import SKIN_RGB, HeadModel, default_head
from renderer.mesh import HeadMesh
from renderer.video import EncodeSettings
from synthesis.motion.maths import euler_to_matrix

log = logging.getLogger(__name__)

SHADER_DIR = Path(__file__).resolve().parent / "shaders"


def _egl_context_works() -> bool:
    """Whether EGL can create an OpenGL 3.3 core context on its first device (as pyrender does),
    checked through ctypes so that PyOpenGL's platform is not yet fixed. Never raises."""
    try:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
    except OSError:
        return False
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query_devices_ptr = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    platform_display_ptr = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if not query_devices_ptr or not platform_display_ptr:
        return False
    vp, i32 = ctypes.c_void_p, ctypes.c_int32
    query_devices = ctypes.CFUNCTYPE(ctypes.c_uint, i32, ctypes.POINTER(vp), ctypes.POINTER(i32))(
        query_devices_ptr
    )
    platform_display = ctypes.CFUNCTYPE(vp, ctypes.c_uint, vp, vp)(platform_display_ptr)
    devices, n_devices = (vp * 4)(), i32(0)
    if not query_devices(4, devices, ctypes.byref(n_devices)) or n_devices.value < 1:
        return False
    egl_platform_device_ext = 0x313F
    display = platform_display(egl_platform_device_ext, devices[0], None)
    egl.eglInitialize.argtypes = [vp, vp, vp]
    if not display or not egl.eglInitialize(vp(display), None, None):
        return False
    try:
        egl.eglBindAPI(0x30A2)  # EGL_OPENGL_API
        config, n_configs = vp(), i32(0)
        # EGL_SURFACE_TYPE: PBUFFER, EGL_RENDERABLE_TYPE: OPENGL, EGL_NONE.
        config_attribs = (i32 * 5)(0x3033, 0x0001, 0x3040, 0x0008, 0x3038)
        egl.eglChooseConfig.argtypes = [vp, vp, ctypes.POINTER(vp), i32, ctypes.POINTER(i32)]
        if not egl.eglChooseConfig(
            vp(display), config_attribs, ctypes.byref(config), 1, ctypes.byref(n_configs)
        ):
            return False
        if n_configs.value < 1:
            return False
        # Major 3, minor 3, core profile, EGL_NONE.
        context_attribs = (i32 * 7)(0x3098, 3, 0x30FB, 3, 0x30FD, 1, 0x3038)
        egl.eglCreateContext.restype = vp
        egl.eglCreateContext.argtypes = [vp, vp, vp, vp]
        context = egl.eglCreateContext(vp(display), config, None, context_attribs)
        if not context:
            return False
        egl.eglDestroyContext.argtypes = [vp, vp]
        egl.eglDestroyContext(vp(display), vp(context))
        return True
    finally:
        egl.eglTerminate.argtypes = [vp]
        egl.eglTerminate(vp(display))


if "PYOPENGL_PLATFORM" not in os.environ:
    if _egl_context_works():
        os.environ["PYOPENGL_PLATFORM"] = "egl"
    else:
        log.warning("EGL could not create an OpenGL context; falling back to OSMesa")
        os.environ["PYOPENGL_PLATFORM"] = "osmesa"

# pyrender 0.1.45 still uses np.infty, which NumPy 2 removed; restore the alias before import.
if not hasattr(np, "infty"):
    np.infty = np.inf

import pyrender  # noqa: E402
from OpenGL import GL  # noqa: E402
from pyrender.constants import RenderFlags  # noqa: E402
from pyrender.shader_program import ShaderProgram, ShaderProgramCache  # noqa: E402

# One OpenGL renderer at a time per process: PyOpenGL keeps per-context state in globals, and a
# background worker with several threads must not interleave two clips' GL calls.
RENDER_LOCK = threading.Lock()

# pyrender's EGL platform terminates the EGL display when a context is deleted, and every
# context on a device shares that display: closing one renderer breaks any other still open.
_open_renderers: set[int] = set()


@dataclass(frozen=True)
class RenderSettings:
    """How a clip looks. Lengths in metres in the head's frame (see module docstring)."""

    size_px: int = 480  # width and height of the square frame; even (yuv420p needs it)
    background_rgb: tuple[float, float, float] = (0.80, 0.82, 0.85)  # sRGB floats in [0, 1]
    camera_yfov_deg: float = 21.0  # vertical field of view
    camera_distance_m: float = 1.0  # from the camera to the pivot, along z
    camera_height_m: float = 0.10  # camera above the pivot: slightly above eye level (0.064)
    look_at_height_m: float = 0.045  # the point the camera aims at, above the pivot
    key_light_intensity: float = 1.5  # directional light from the upper left front
    fill_light_intensity: float = 0.45  # directional light from the right
    rim_light_intensity: float = 0.5  # directional light from behind and above
    ambient_intensity: float = 0.16  # uniform ambient light
    skin_roughness: float = 0.75  # 0 glossy .. 1 matte
    translations: bool = False  # apply tx, ty, tz (the study rendered rotations only)
    crf_h264: int = 20  # x264 constant rate factor (lower is better quality)
    crf_vp9: int = 33  # libvpx-vp9 constant quality
    h264_preset: str = "veryfast"  # x264 speed preset
    audio_bitrate_kbps: int = 96  # AAC (mp4) and Opus (webm)

    @property
    def encode(self) -> EncodeSettings:
        """The codec part of these settings, for :func:`renderer.video.encode_video`."""
        return EncodeSettings(
            crf_h264=self.crf_h264,
            h264_preset=self.h264_preset,
            crf_vp9=self.crf_vp9,
            audio_bitrate_kbps=self.audio_bitrate_kbps,
        )

    def __post_init__(self):
        if not isinstance(self.size_px, int) or self.size_px < 16 or self.size_px % 2:
            raise ValueError(f"size_px must be an even integer >= 16, got {self.size_px!r}")
        if len(self.background_rgb) != 3 or not all(
            isinstance(c, float) and 0.0 <= c <= 1.0 for c in self.background_rgb
        ):
            raise ValueError(
                f"background_rgb must be three floats in [0, 1], got {self.background_rgb!r}"
            )
        if not 1.0 <= self.camera_yfov_deg <= 120.0:
            raise ValueError(f"camera_yfov_deg must be in [1, 120], got {self.camera_yfov_deg}")
        if self.camera_distance_m <= 0.2:
            raise ValueError(f"camera_distance_m must exceed 0.2, got {self.camera_distance_m}")
        if not 0.0 <= self.skin_roughness <= 1.0:
            raise ValueError(f"skin_roughness must be in [0, 1], got {self.skin_roughness}")
        for name in ("crf_h264", "crf_vp9"):
            if not 0 <= getattr(self, name) <= 51:
                raise ValueError(f"{name} must be in [0, 51], got {getattr(self, name)}")


def head_poses(rotations_deg, translations_mm=None) -> np.ndarray:
    """The (T, 4, 4) model matrices for T frames at once: rotate by Euler angles
    ``rotations_deg`` (T, 3) = (rx, rz, ry) in degrees, ``R = Rx @ Rz @ Ry``, about the pivot
    (the origin), then translate by ``translations_mm`` ((T, 3) tx, ty, tz in millimetres, or
    None for no translation). One call for a whole clip: frame by frame, the small NumPy
    arrays of the same arithmetic were about 6 % of the render thread's time (a profile of 225
    frames, ``docs/encoding.md``). Raises ValueError for arrays of another shape."""
    rotations = np.asarray(rotations_deg, dtype=np.float64)
    if rotations.ndim != 2 or rotations.shape[1] != 3:
        raise ValueError(f"rotations_deg must have shape (T, 3), got {rotations.shape}")
    if translations_mm is not None and np.shape(translations_mm) != rotations.shape:
        raise ValueError(
            f"translations_mm must have shape {rotations.shape}, got {np.shape(translations_mm)}"
        )
    poses = np.zeros((len(rotations), 4, 4))
    poses[:, :3, :3] = euler_to_matrix(rotations)
    poses[:, 3, 3] = 1.0
    if translations_mm is not None:
        poses[:, :3, 3] = np.asarray(translations_mm, dtype=float) / 1000.0
    return poses


def head_pose(rotation_deg, translation_mm=None) -> np.ndarray:
    """The (4, 4) model matrix for one frame (:func:`head_poses` of one row)."""
    rotation = np.asarray(rotation_deg, dtype=np.float64)[None]
    translation = None if translation_mm is None else np.asarray(translation_mm)[None]
    return head_poses(rotation, translation)[0]


def _look_at(eye, target) -> np.ndarray:
    """Camera pose (OpenGL convention: looks down its -z, +y up) at ``eye`` aimed at ``target``."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross((0.0, 1.0, 0.0), back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, up, back, eye
    return pose


def _light_pose(direction) -> np.ndarray:
    """Pose of a directional light shining along ``direction`` (pyrender lights shine down -z)."""
    return _look_at((0.0, 0.0, 0.0), np.asarray(direction, float))


def _mesh(parts, roughness: float, enclosed=None) -> "pyrender.Mesh":
    """One pyrender mesh of a single primitive holding every part: smooth normals per part,
    each part's colour on its vertices, opaque. One primitive rather than one per part because
    pyrender binds the material and every light again for each primitive, a Python cost that
    was a third of a frame with the head's eight parts. ``enclosed`` (one face mask per part,
    :attr:`renderer.head.HeadModel.enclosed`) names faces buried inside another part, left out
    of the draw; the normals still come from the whole parts."""
    positions, normals, colors, indices = [], [], [], []
    n_vertices = 0
    if enclosed is None:
        enclosed = [np.zeros(len(part.mesh.faces), dtype=bool) for part in parts]
    for part, buried in zip(parts, enclosed, strict=True):
        positions.append(part.mesh.vertices)
        normals.append(part.mesh.vertex_normals)
        colors.append(np.column_stack([part.colors, np.ones(len(part.mesh.vertices))]))
        indices.append(part.mesh.faces[~buried] + n_vertices)
        n_vertices += len(part.mesh.vertices)
    material = pyrender.MetallicRoughnessMaterial(
        baseColorFactor=[1.0, 1.0, 1.0, 1.0],
        metallicFactor=0.0,
        roughnessFactor=float(roughness),
        alphaMode="OPAQUE",
    )
    primitive = pyrender.Primitive(
        positions=np.concatenate(positions).astype(np.float32),
        normals=np.concatenate(normals).astype(np.float32),
        color_0=np.concatenate(colors).astype(np.float32),
        indices=np.concatenate(indices).astype(np.uint32),
        material=material,
    )
    return pyrender.Mesh(primitives=[primitive])


def _custom_mesh(head: HeadMesh, roughness: float) -> "pyrender.Mesh":
    """One pyrender mesh of the researcher's meshes, one primitive each, drawn opaque (a head
    has no see-through parts, and pyrender's default blending would sort them). Meshes that
    bring a material (a colour or a texture) keep it; those with vertex colours or none get the
    built-in head's matte skin material, the latter in its skin colour."""
    mesh = pyrender.Mesh.from_trimesh(list(head.meshes), smooth=True)
    for source, primitive in zip(head.meshes, mesh.primitives, strict=True):
        material = primitive.material
        material.alphaMode = "OPAQUE"
        if source.visual.kind != "texture":
            material.metallicFactor = 0.0
            material.roughnessFactor = float(roughness)
            if source.visual.kind is None:
                material.baseColorFactor = [*SKIN_RGB, 1.0]
    return mesh


# A custom head fills this share of the frame's height (or width) at rest, leaving room to turn.
FRAME_FILL = 0.8


def _framing_camera(settings: RenderSettings, head: HeadMesh):
    """A camera on the +z axis looking straight at the centre of ``head``'s bounds, far enough
    away that the bounds fill :data:`FRAME_FILL` of the frame. Returns ``(camera, pose)``."""
    low, high = head.bounds_m
    center = (low + high) / 2
    half_extent_m = max(high[0] - low[0], high[1] - low[1]) / 2 / FRAME_FILL
    eye_z = high[2] + half_extent_m / np.tan(np.radians(settings.camera_yfov_deg) / 2)
    reach_m = head.radius_m  # no vertex comes closer to the camera than eye_z - reach_m
    camera = pyrender.PerspectiveCamera(
        yfov=np.radians(settings.camera_yfov_deg),
        znear=max(eye_z - reach_m, 1e-3 * eye_z) / 2,
        zfar=2 * (eye_z + reach_m),
        aspectRatio=1.0,
    )
    return camera, _look_at((center[0], center[1], eye_z), center)


def build_scene(settings: RenderSettings, head: HeadModel | HeadMesh):
    """The scene for a clip: head and neck at rest, camera, three lights, ambient light.

    The built-in head (a :class:`HeadModel`) is seen by the camera of ``settings``; a
    researcher's :class:`HeadMesh` is framed from its bounds (:func:`_framing_camera`), and its
    neck node is empty (the whole mesh turns). Returns ``(scene, head_node, neck_node)``; a frame
    only changes the two nodes' poses.
    """
    ambient = settings.ambient_intensity
    scene = pyrender.Scene(
        bg_color=[*map(float, settings.background_rgb), 1.0],
        ambient_light=[float(ambient)] * 3,
    )
    if isinstance(head, HeadMesh):
        head_node = scene.add(_custom_mesh(head, settings.skin_roughness), name="head")
        neck_node = pyrender.Node(name="neck")  # empty: the frame's neck pose moves nothing
        scene.add_node(neck_node)
        camera, camera_pose = _framing_camera(settings, head)
    else:
        head_node = scene.add(
            _mesh(head.head_parts, settings.skin_roughness, head.enclosed), name="head"
        )
        neck_node = scene.add(_mesh([head.neck], settings.skin_roughness), name="neck")
        camera = pyrender.PerspectiveCamera(
            yfov=np.radians(settings.camera_yfov_deg), znear=0.05, zfar=10.0, aspectRatio=1.0
        )
        eye = (0.0, settings.camera_height_m, settings.camera_distance_m)
        camera_pose = _look_at(eye, (0.0, settings.look_at_height_m, 0.0))
    scene.add(camera, pose=camera_pose)
    for direction, intensity in (
        ((0.55, -0.45, -0.70), settings.key_light_intensity),  # from upper left front
        ((-0.80, -0.10, -0.55), settings.fill_light_intensity),  # from the right
        ((0.0, -0.55, 0.85), settings.rim_light_intensity),  # from behind and above
    ):
        if intensity > 0:
            light = pyrender.DirectionalLight(color=[1.0, 1.0, 1.0], intensity=float(intensity))
            scene.add(light, pose=_light_pose(direction))
    return scene, head_node, neck_node


class _UniformCachingProgram(ShaderProgram):
    """pyrender's shader program, skipping a ``set_uniform`` whose value the program already
    holds. pyrender sets every uniform (camera, material, each light) again for every primitive
    of every frame, each through a ``glGetUniformLocation`` lookup, though only the model matrix
    changes between frames; a program keeps its uniforms' values, so skipping the repeats
    changes nothing drawn and saves about a fifth of the GL thread's CPU time (measured in
    ``docs/encoding.md``)."""

    def set_uniform(self, name, value, unsigned=False):
        if isinstance(value, np.ndarray):
            key = (value.tobytes(), value.dtype.str, value.shape, unsigned)
        else:
            key = (type(value), value, unsigned)
        values = self.__dict__.setdefault("_uniform_values", {})
        if values.get(name) != key:
            values[name] = key
            super().set_uniform(name, value, unsigned)

    def forget(self, name: str) -> None:
        """Set ``name`` next time: its value was changed behind this cache's back."""
        self.__dict__.get("_uniform_values", {}).pop(name, None)

    def delete(self):
        self.__dict__.pop("_uniform_values", None)
        super().delete()


class _HeadShaderCache(ShaderProgramCache):
    """pyrender's shader cache with its lit mesh shaders swapped for the per-vertex ones in
    ``renderer/shaders`` (about three times cheaper per pixel on llvmpipe): ``head`` for
    untextured primitives, ``textured`` for a custom mesh with a base colour texture; every other
    program (flat, depth, segmentation) is pyrender's own. Every program skips repeated uniform
    values (:class:`_UniformCachingProgram`)."""

    def get_program(self, vertex_shader, fragment_shader, geometry_shader=None, defines=None):
        if (vertex_shader, fragment_shader) == ("mesh.vert", "mesh.frag"):
            name = "textured" if "HAS_BASE_COLOR_TEX" in (defines or {}) else "head"
            vertex_shader = str(SHADER_DIR / f"{name}.vert")
            fragment_shader = str(SHADER_DIR / f"{name}.frag")
        program = super().get_program(vertex_shader, fragment_shader, geometry_shader, defines)
        if type(program) is ShaderProgram:  # built by pyrender's cache just now: add the check
            program.__class__ = _UniformCachingProgram
        return program


# Pixels of margin around the head's projected bounds: every sample a triangle covers lies
# inside the pixels its vertices span, so none would do; two leave room for rounding.
SCISSOR_MARGIN_PX = 2


class _ScreenBounds:
    """The screen-space box (pixels, OpenGL's bottom-left origin) whose resolved pixels a frame
    can change: the union of this frame's and the previous frame's projected mesh bounds.

    The background is one flat colour and nothing but the meshes is drawn, so outside every
    mesh's projected bounds all four samples of a pixel are the clear colour and its resolved
    value is the background. Resolving only this box (the resolve blit under the scissor test)
    into a single-sample buffer that already holds the background elsewhere gives the same
    pixels as resolving the whole frame; the previous frame's box is included so that where the
    head was is resolved back to background. The first frame resolves the whole frame. The
    multisampled buffers are still cleared whole: a scissored clear is slower on llvmpipe than
    its full-frame fast clear (measured in ``docs/encoding.md``)."""

    def __init__(self, scene, size_px: int):
        self._size = size_px
        camera_node = scene.main_camera_node
        projection = camera_node.camera.get_projection_matrix(size_px, size_px)
        self._view_projection = projection @ np.linalg.inv(scene.get_pose(camera_node))
        self._meshes = []  # (node, its vertices as homogeneous columns (4, N))
        for node in scene.mesh_nodes:
            points = np.concatenate([p.positions for p in node.mesh.primitives])
            self._meshes.append((node, np.vstack([points.T, np.ones(len(points))])))
        self.reset()

    def reset(self) -> None:
        """Resolve the whole frame next time (the first frame, or after a failed one)."""
        self._previous = (0, 0, self._size, self._size)

    def _current(self, scene) -> tuple[int, int, int, int]:
        """This frame's projected bounds as (x0, y0, x1, y1), padded and clamped to the frame."""
        size = self._size
        low, high = np.full(2, np.inf), np.full(2, -np.inf)
        for node, points in self._meshes:
            clip = (self._view_projection @ scene.get_pose(node)) @ points
            if np.any(clip[3] <= 1e-9):  # a vertex at or behind the camera: no safe box
                return (0, 0, size, size)
            pixels = (clip[:2] / clip[3] * 0.5 + 0.5) * size
            low = np.minimum(low, pixels.min(axis=1))
            high = np.maximum(high, pixels.max(axis=1))
        x0, y0 = np.floor(low).astype(int) - SCISSOR_MARGIN_PX
        x1, y1 = np.ceil(high).astype(int) + SCISSOR_MARGIN_PX
        return (max(int(x0), 0), max(int(y0), 0), min(int(x1), size), min(int(y1), size))

    def resolve_box(self, scene) -> tuple[int, int, int, int]:
        """The box to resolve for the scene's current poses, as (x, y, width, height)."""
        current, previous = self._current(scene), self._previous
        self._previous = current
        x0, y0 = min(current[0], previous[0]), min(current[1], previous[1])
        x1, y1 = max(current[2], previous[2]), max(current[3], previous[3])
        return (x0, y0, max(x1 - x0, 0), max(y1 - y0, 0))


def _read_color_only(gl_renderer, out: np.ndarray, box=None) -> np.ndarray:
    """Replacement for pyrender 0.1.45's ``Renderer._read_main_framebuffer``: resolve the
    multisampled colour buffer (only ``box``, (x, y, width, height), when given; see
    :class:`_ScreenBounds`) and read the whole frame into ``out``, a preallocated C-contiguous
    (H, W, 4) or (H, W, 3) uint8 array, as OpenGL holds it (RGBA or RGB, bottom row first).
    It skips the depth read and its
    linearisation (a third of a frame on llvmpipe, and a video never uses it), and reads RGBA
    into a reused array: Mesa copies RGBA rows as they are where RGB takes a per-pixel
    conversion, and no new buffer is allocated per frame (measured in ``docs/encoding.md``)."""
    width, height = gl_renderer._main_fb_dims
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, gl_renderer._main_fb_ms)
    GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, gl_renderer._main_fb)
    if box is not None:
        GL.glScissor(*box)
        GL.glEnable(GL.GL_SCISSOR_TEST)
    GL.glBlitFramebuffer(
        0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR
    )
    if box is not None:
        GL.glDisable(GL.GL_SCISSOR_TEST)
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, gl_renderer._main_fb)
    pixel_format = GL.GL_RGBA if out.shape[2] == 4 else GL.GL_RGB
    GL.glReadPixels(0, 0, width, height, pixel_format, GL.GL_UNSIGNED_BYTE, out)
    return out


@dataclass(frozen=True)
class _Draw:
    """One primitive's draw call as pyrender 0.1.45's ``_bind_and_draw_primitive`` makes it for
    a lit frame, with every value but the model matrix worked out once."""

    program: ShaderProgram
    model_location: int
    vertex_array: int
    mode: int
    n_indices: int | None  # None: drawn as arrays of n_positions
    n_positions: int
    n_instances: int
    textures: tuple  # pyrender Textures, bound to units 0, 1, ... in this order
    blend: bool  # alpha blending (alphaMode "BLEND") rather than (ONE, ZERO)
    wireframe: bool
    cull: bool
    points: bool


# The material's textures in the order pyrender binds them to texture units.
_TEXTURE_ORDER = (
    ("NORMAL", "normalTexture"),
    ("OCCLUSION", "occlusionTexture"),
    ("EMISSIVE", "emissiveTexture"),
    ("BASE_COLOR", "baseColorTexture"),
    ("METALLIC_ROUGHNESS", "metallicRoughnessTexture"),
    ("DIFFUSE", "diffuseTexture"),
    ("SPECULAR_GLOSSINESS", "specularGlossinessTexture"),
)


class _PoseReplay:
    """pyrender 0.1.45's lit offscreen forward pass (``Renderer._forward_pass``) for a scene in
    which only the mesh nodes' poses change from frame to frame: a clip.

    pyrender's pass, per frame and per primitive, looks its program up, sets every camera,
    light and material uniform again and works out each GL state from the material: about a
    quarter of the render thread's time per frame (a profile in ``docs/encoding.md``), though
    none of it changes within a clip. Built after pyrender has drawn one frame of the scene
    (programs compiled, vertex arrays uploaded, every uniform set), this makes the same GL calls
    in the same order with only the model matrix worked out per frame, so the pixels are
    pyrender's (``tests/renderer/test_replay.py`` compares them). The camera, lights and
    materials must not change while it is in use; :meth:`HeadRenderer.render_motion` holds it
    for one motion only."""

    def __init__(self, gl_renderer, scene, flags: int):
        from pyrender.constants import GLTF, ProgramFlags, TexFlags

        self._gl, self._scene = gl_renderer, scene
        self._draws: dict = {}
        for node in scene.mesh_nodes:
            draws = []
            for primitive in node.mesh.primitives:
                program = gl_renderer._get_primitive_program(
                    primitive, flags, ProgramFlags.USE_MATERIAL
                )
                material = primitive.material
                textures = tuple(
                    getattr(material, attribute)
                    for flag, attribute in _TEXTURE_ORDER
                    if material.tex_flags & getattr(TexFlags, flag)
                )
                draws.append(
                    _Draw(
                        program=program,
                        model_location=GL.glGetUniformLocation(program._program_id, "M"),
                        vertex_array=primitive._vaid,
                        mode=primitive.mode,
                        n_indices=None if primitive.indices is None else primitive.indices.size,
                        n_positions=len(primitive.positions),
                        n_instances=1 if primitive.poses is None else len(primitive.poses),
                        textures=textures,
                        blend=material.alphaMode == "BLEND",
                        wireframe=bool(material.wireframe),
                        cull=not material.doubleSided,
                        points=primitive.mode == GLTF.POINTS,
                    )
                )
            self._draws[node] = draws

    def draw(self) -> None:
        """Draw the scene's current poses into the multisampled framebuffer and flush, as
        ``_forward_pass`` does before it reads the frame back."""
        gl, scene = self._gl, self._scene
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, gl._main_fb_ms)
        GL.glViewport(0, 0, gl.viewport_width, gl.viewport_height)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glDepthRange(0.0, 1.0)
        GL.glClearColor(*scene.bg_color)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_MULTISAMPLE)
        drawn = False
        for node in gl._sorted_mesh_nodes(scene):  # pyrender's order, worked out as it does
            if not node.mesh.is_visible:
                continue
            model = np.ascontiguousarray(scene.get_pose(node), dtype=np.float32)
            for draw in self._draws[node]:
                drawn = True
                GL.glUseProgram(draw.program._program_id)
                GL.glUniformMatrix4fv(draw.model_location, 1, GL.GL_TRUE, model)
                if isinstance(draw.program, _UniformCachingProgram):
                    draw.program.forget("M")
                GL.glBindVertexArray(draw.vertex_array)
                for unit, texture in enumerate(draw.textures):
                    GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
                    texture._bind()
                GL.glEnable(GL.GL_BLEND)
                if draw.blend:
                    GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
                else:
                    GL.glBlendFunc(GL.GL_ONE, GL.GL_ZERO)
                GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE if draw.wireframe else GL.GL_FILL)
                if draw.cull:
                    GL.glEnable(GL.GL_CULL_FACE)
                    GL.glCullFace(GL.GL_BACK)
                else:
                    GL.glDisable(GL.GL_CULL_FACE)
                GL.glDisable(GL.GL_PROGRAM_POINT_SIZE)
                if draw.points:
                    GL.glEnable(GL.GL_PROGRAM_POINT_SIZE)
                    GL.glPointSize(gl.point_size)
                if draw.n_indices is not None:
                    GL.glDrawElementsInstanced(
                        draw.mode,
                        draw.n_indices,
                        GL.GL_UNSIGNED_INT,
                        ctypes.c_void_p(0),
                        draw.n_instances,
                    )
                else:
                    GL.glDrawArraysInstanced(draw.mode, 0, draw.n_positions, draw.n_instances)
                GL.glBindVertexArray(0)
        if drawn:
            GL.glUseProgram(0)
        GL.glFlush()


def _destroy_context_only(platform) -> None:
    """pyrender's ``EGLPlatform.delete_context`` without its ``eglTerminate``, which would end
    the display that every other context of the process shares."""
    from OpenGL.EGL import EGL_NO_CONTEXT, EGL_NO_SURFACE, eglDestroyContext, eglMakeCurrent

    if platform._egl_display is not None and platform._egl_context is not None:
        eglMakeCurrent(platform._egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)
        eglDestroyContext(platform._egl_display, platform._egl_context)
    platform._egl_context = platform._egl_display = None


def upright(raw: np.ndarray) -> np.ndarray:
    """The (H, W, 3) RGB picture, row 0 at the top, of a raw frame from
    :meth:`HeadRenderer.render_into`: a view, no copy."""
    return raw[::-1, :, :3]


class HeadRenderer:
    """Renders head poses offscreen; one instance per clip (one context, one scene).

    Use as a context manager, or call :meth:`close`. Frames are (size_px, size_px, 3) uint8 RGB,
    row 0 at the top. Only one may be open per process at a time (RuntimeError otherwise: with
    pyrender's EGL platform, closing one context breaks the others), though it may have a
    :meth:`sibling` for another thread. Not thread-safe: take :data:`RENDER_LOCK` around its
    whole life when several threads of one process may render.
    """

    def __init__(
        self,
        settings: RenderSettings | None = None,
        head: HeadModel | HeadMesh | None = None,
        *,
        _sibling: bool = False,
    ):
        if _open_renderers and not _sibling:
            raise RuntimeError("another HeadRenderer is open in this process; close it first")
        self._offscreen = None
        self.settings = settings or RenderSettings()
        self.head = head or default_head()
        self.scene, self._head_node, self._neck_node = build_scene(self.settings, self.head)
        size = self.settings.size_px
        self._offscreen = pyrender.OffscreenRenderer(size, size)
        if _sibling:
            # Destroy only this context when closed: the display stays for the first renderer.
            platform = self._offscreen._platform
            platform.delete_context = lambda: _destroy_context_only(platform)
        else:
            _open_renderers.add(id(self))
        # pyrender 0.1.45 internals (the version is pinned): the GL renderer and its platform.
        self._gl = self._offscreen._renderer
        self._platform = self._offscreen._platform
        self._gl._program_cache = _HeadShaderCache()
        self._framebuffers = self._platform.supports_framebuffers()
        if self._framebuffers:
            self._gl._read_main_framebuffer = lambda scene, flags: _read_color_only(
                self._gl, self._target, self._resolve_box
            )
        # Made current once for the clip, not per frame: pyrender's OSMesa platform leaks
        # memory on every make_current, and EGL gains nothing from repeating it.
        self._platform.make_current()
        self._gl.viewport_width = self._gl.viewport_height = size
        # The part of the frame each resolve covers; None resolves the whole frame (tests).
        self._resolve_bounds: _ScreenBounds | None = _ScreenBounds(self.scene, size)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        """Free the OpenGL context; safe to call twice."""
        if self._offscreen is not None:
            self._offscreen.delete()
            self._offscreen = None
            _open_renderers.discard(id(self))

    @property
    def can_have_sibling(self) -> bool:
        """Whether :meth:`sibling` works here: on EGL with framebuffer objects (not OSMesa)."""
        return self._framebuffers and os.environ.get("PYOPENGL_PLATFORM") == "egl"

    def sibling(self) -> "HeadRenderer":
        """A second renderer of the same settings and head, with its own context and scene, for
        drawing other frames of the same clip in another thread while this one is open: call it
        in that thread (it makes its context current there) and close it there, before this one
        is closed. The two contexts share Mesa's rasteriser threads, so while one thread works
        out its next frame the rasteriser draws the other's (``docs/encoding.md``)."""
        if self._offscreen is None:
            raise RuntimeError("this HeadRenderer is closed")
        if not self.can_have_sibling:
            raise RuntimeError("a sibling renderer needs EGL with framebuffer objects")
        return HeadRenderer(self.settings, self.head, _sibling=True)

    @property
    def raw_shape(self) -> tuple[int, int, int]:
        """Shape of the arrays :meth:`render_into` fills: (size_px, size_px, 4)."""
        return (self.settings.size_px, self.settings.size_px, 4)

    def render_into(
        self, out: np.ndarray, rotation_deg, translation_mm=None, *, unlit: bool = False
    ) -> np.ndarray:
        """Draw one frame (pose as in :meth:`render`) into ``out``, a C-contiguous
        :attr:`raw_shape` uint8 array, as OpenGL holds it: RGBA, row 0 at the bottom
        (:func:`upright` views it the right way up). Returns ``out``; allocates and copies
        nothing, so a caller can cycle a few reused arrays through an encoder. An (H, W, 3)
        ``out`` gets RGB instead (Mesa reads RGB slower, but dropping alpha afterwards in numpy
        is slower still: what :meth:`render` uses)."""
        self._check_out(out)
        return self._draw_pose(out, head_pose(rotation_deg, translation_mm), unlit=unlit)

    def _check_out(self, out: np.ndarray) -> None:
        if self._offscreen is None:
            raise RuntimeError("this HeadRenderer is closed")
        size = self.settings.size_px
        if (
            out.shape not in ((size, size, 4), (size, size, 3))
            or out.dtype != np.uint8
            or not out.flags.c_contiguous
        ):
            raise ValueError(f"out must be a C-contiguous {self.raw_shape} uint8 array")

    def _draw_pose(
        self, out: np.ndarray, pose: np.ndarray, *, unlit: bool = False, replay=None
    ) -> np.ndarray:
        """Draw the head at model matrix ``pose`` into ``out`` (checked by the caller), through
        pyrender's pass or, when given, ``replay`` (a :class:`_PoseReplay` of this scene)."""
        self.scene.set_pose(self._head_node, pose)
        neck_pose = np.eye(4)
        neck_pose[:3, 3] = pose[:3, 3]
        self.scene.set_pose(self._neck_node, neck_pose)
        flags = RenderFlags.FLAT if unlit else RenderFlags.NONE
        if self._framebuffers:
            self._target = out
            bounds = self._resolve_bounds
            self._resolve_box = None if bounds is None else bounds.resolve_box(self.scene)
            try:
                if replay is None:
                    self._gl.render(self.scene, flags | RenderFlags.OFFSCREEN)
                else:
                    replay.draw()
                    _read_color_only(self._gl, out, self._resolve_box)
            except BaseException:
                if bounds is not None:
                    bounds.reset()  # the resolved buffer may not hold this frame's box
                raise
            finally:
                self._target = self._resolve_box = None
        else:  # OSMesa without framebuffer objects: pyrender reads the window's buffer
            self._gl.render(self.scene, flags)
            out[::-1, :, :3] = self._gl.read_color_buf()
            if out.shape[2] == 4:
                out[..., 3] = 255
        return out

    def render_motion(self, motion, take: Callable[[], np.ndarray]) -> Iterator[np.ndarray]:
        """Draw every row of a :class:`synthesis.motion.maths.Motion`, lit, each into a buffer
        from ``take()`` (a C-contiguous :attr:`raw_shape` uint8 array, as for
        :meth:`render_into`), and yield the filled buffers in order, lazily. The clip path: the
        poses are worked out for the whole motion at once, and after pyrender has drawn the
        first frame the others replay its GL calls with only the poses changed
        (:class:`_PoseReplay`, the same pixels). Nothing but the poses may change in the scene
        while this runs. Translations are applied only when the settings ask for them."""
        data = np.asarray(motion.data, dtype=np.float64)
        poses = head_poses(data[:, :3], data[:, 3:6] if self.settings.translations else None)
        replay = None
        for index, pose in enumerate(poses):
            out = take()
            self._check_out(out)
            yield self._draw_pose(out, pose, replay=replay)
            if index == 0 and self._framebuffers:
                replay = _PoseReplay(self._gl, self.scene, RenderFlags.OFFSCREEN)

    def render(self, rotation_deg, translation_mm=None, *, unlit: bool = False) -> np.ndarray:
        """One frame of the head rotated by ``rotation_deg`` (rx, rz, ry degrees) and, when given,
        translated by ``translation_mm`` (tx, ty, tz). ``unlit`` draws each part in its exact
        flat colour (for finding parts by colour). Returns a new (size_px, size_px, 3) uint8."""
        if getattr(self, "_scratch", None) is None:
            self._scratch = np.empty((self.settings.size_px, self.settings.size_px, 3), np.uint8)
        raw = self.render_into(self._scratch, rotation_deg, translation_mm, unlit=unlit)
        return np.ascontiguousarray(raw[::-1])  # whole rows: a fast copy, unlike dropping alpha

    def poses(self, motion) -> Iterator[tuple[np.ndarray, np.ndarray | None]]:
        """``(rotation_deg, translation_mm or None)`` for each row of a motion: translations
        only when the settings ask for them."""
        for row in np.asarray(motion.data):
            yield row[:3], (row[3:6] if self.settings.translations else None)

    def frames(self, motion) -> Iterator[np.ndarray]:
        """The frames of a :class:`synthesis.motion.maths.Motion`, one new array per row, lazily.
        Translations are applied only when the settings ask for them."""
        for rotation, translation in self.poses(motion):
            yield self.render(rotation, translation)
