"""Read and write Master Motor Map (MMM) motion files.

Only the first ``<Motion>`` of a file is read: in KIT-ML files it is the human subject, later ones are
objects of the scene. Every per-frame tag but ``Timestep`` and ``JointPosition`` is optional. The XML
is parsed with defusedxml, so entity expansion and external entities are refused.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree.ElementTree import Element, ParseError

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml.ElementTree import fromstring

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.joints import JOINT_SUFFIX, KITML_JOINTS


@dataclass
class MMMMotion:
    """One subject's motion from an MMM file.

    :ivar joint_names: names as in ``<JointOrder>`` (``"BLNx_joint"``), length J.
    :ivar joint_angles: [T, J] float32 joint angles in radians, columns in ``joint_names`` order.
    :ivar timesteps: [T] float64 seconds, strictly increasing (0, 0.01, ... at 100 Hz).
    :ivar root_position: [T, 3] float64 millimetres, or None where the file has none.
    :ivar root_rotation: [T, 3] float64 Euler angles in radians, or None.
    :ivar height: subject height in metres (``ModelProcessorConfig/Height``), or None.
    :ivar mass: subject mass in kilograms, or None.
    :ivar name: the ``Motion`` element's ``name`` attribute, or None.
    :ivar model_file: the ``Model/File`` text, or None.
    """

    joint_names: list[str]
    joint_angles: np.ndarray
    timesteps: np.ndarray
    root_position: np.ndarray | None = None
    root_rotation: np.ndarray | None = None
    height: float | None = None
    mass: float | None = None
    name: str | None = None
    model_file: str | None = "mmm.xml"
    extra: dict[str, str] = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.joint_angles.shape[0])

    @property
    def frame_rate(self) -> float:
        """Frames per second, from the median timestep difference (100.0 for KIT-ML)."""
        if self.num_frames < 2:
            return 100.0
        return float(1.0 / np.median(np.diff(self.timesteps)))

    @property
    def duration(self) -> float:
        """Seconds covered by the frames: frame count over frame rate (378 frames at 100 Hz: 3.78 s)."""
        return self.num_frames / self.frame_rate

    def missing_joints(self, required: Sequence[str] = KITML_JOINTS) -> list[str]:
        """Names of ``required`` joints that this motion lacks, in ``required`` order."""
        present = {_canonical(n) for n in self.joint_names}
        return [n for n in required if _canonical(n) not in present]

    def joint_index(self, name: str) -> int:
        """Column of a joint, by full (``"LKx_joint"``) or short (``"LKx"``) name."""
        wanted = _canonical(name)
        for i, n in enumerate(self.joint_names):
            if _canonical(n) == wanted:
                return i
        raise KeyError(f"motion has no joint {name!r}")

    def select_joints(self, names: Sequence[str] = KITML_JOINTS) -> np.ndarray:
        """[T, len(names)] float32 angles of the named joints, in the order given.

        :raises KeyError: naming every missing joint.
        """
        missing = self.missing_joints(names)
        if missing:
            raise KeyError(f"motion lacks {len(missing)} joint(s): {', '.join(missing)}")
        columns = [self.joint_index(n) for n in names]
        return np.ascontiguousarray(self.joint_angles[:, columns])


def _canonical(name: str) -> str:
    return name[: -len(JOINT_SUFFIX)] if name.endswith(JOINT_SUFFIX) else name


def read_mmm(path: str | Path) -> MMMMotion:
    """Read the first motion of an MMM file.

    :raises DataFormatError: naming the file, the frame or element, and the problem.
    """
    path = Path(path)
    return parse_mmm(path.read_bytes(), source=str(path))


def parse_mmm(data: bytes | str, source: str = "<bytes>") -> MMMMotion:
    """Parse MMM XML given as bytes or text; ``source`` names it in errors."""
    try:
        root = fromstring(data)
    except ParseError as err:
        raise DataFormatError(source, "", f"malformed XML ({err})") from err
    except DefusedXmlException as err:
        raise DataFormatError(source, "", f"refused unsafe XML ({type(err).__name__})") from err
    except (ValueError, LookupError, UnicodeError, RecursionError, TypeError) as err:  # encodings, odd bytes
        raise DataFormatError(source, "", f"malformed XML ({type(err).__name__}: {err})") from err
    motion = root if root.tag == "Motion" else root.find("Motion")
    if motion is None:
        raise DataFormatError(source, "", "no <Motion> element")
    order = motion.find("JointOrder")
    if order is None:
        raise DataFormatError(source, "Motion", "no <JointOrder> element")
    joint_names = [j.get("name", "") for j in order.findall("Joint")]
    if not joint_names or any(not n for n in joint_names):
        raise DataFormatError(source, "JointOrder", "joints must be listed with a name attribute")
    frames_el = motion.find("MotionFrames")
    frames = frames_el.findall("MotionFrame") if frames_el is not None else []
    if not frames:
        raise DataFormatError(source, "MotionFrames", "the motion has no frames")

    n_joints = len(joint_names)
    timesteps = _column(frames, "Timestep", 1, source, required=True)[:, 0]
    angles = _column(frames, "JointPosition", n_joints, source, required=True).astype(np.float32)
    if np.any(np.diff(timesteps) <= 0):
        bad = int(np.argmax(np.diff(timesteps) <= 0)) + 1
        raise DataFormatError(
            source,
            f"frame {bad}",
            f"timesteps must increase, got {timesteps[bad - 1]!r} then {timesteps[bad]!r}",
        )
    config = motion.find("ModelProcessorConfig")
    return MMMMotion(
        joint_names=joint_names,
        joint_angles=angles,
        timesteps=timesteps,
        root_position=_column(frames, "RootPosition", 3, source),
        root_rotation=_column(frames, "RootRotation", 3, source),
        height=_optional_float(config, "Height", source),
        mass=_optional_float(config, "Mass", source),
        name=motion.get("name"),
        model_file=motion.findtext("Model/File"),
    )


def _column(frames: list[Element], tag: str, width: int, source: str, required: bool = False) -> np.ndarray | None:
    """[T, width] float64 values of one per-frame tag; None when optional and absent everywhere."""
    texts = [f.findtext(tag) for f in frames]
    if all(t is None for t in texts):
        if required:
            raise DataFormatError(source, "frame 0", f"no <{tag}>")
        return None
    rows: list[list[str]] = []
    for i, text in enumerate(texts):
        if text is None:
            raise DataFormatError(source, f"frame {i}", f"no <{tag}>")
        row = text.split()
        if len(row) != width:
            raise DataFormatError(source, f"frame {i} <{tag}>", f"expected {width} values, found {len(row)}")
        rows.append(row)
    try:
        values = np.array(rows, dtype=np.float64)
    except ValueError:
        values = None
    if values is None or not np.all(np.isfinite(values)):
        for i, row in enumerate(rows):
            for j, token in enumerate(row):
                try:
                    ok = np.isfinite(float(token))
                except ValueError:
                    raise DataFormatError(source, f"frame {i} <{tag}> value {j}", f"not a number: {token!r}") from None
                if not ok:
                    raise DataFormatError(source, f"frame {i} <{tag}> value {j}", f"not finite: {token!r}")
    return values


def _optional_float(parent: Element | None, tag: str, source: str) -> float | None:
    text = parent.findtext(tag) if parent is not None else None
    if text is None or not text.strip():
        return None
    try:
        return float(text)
    except ValueError:
        raise DataFormatError(source, f"ModelProcessorConfig/{tag}", f"not a number: {text!r}") from None


def format_mmm(motion: MMMMotion, significant_digits: int | None = None) -> str:
    """MMM XML text of a motion, in the layout of the KIT-ML release files.

    :param significant_digits: digits per value; None writes every value exactly (9 significant
        digits for the float32 joint angles, 17 for the float64 fields), so that
        ``parse_mmm(format_mmm(m))`` gives back the same arrays. The release itself uses 6.
    """
    f32 = f"%.{significant_digits or 9}g"
    f64 = f"%.{significant_digits or 17}g"
    n_joints = len(motion.joint_names)
    joint_fmt = " ".join([f32] * n_joints) + " "
    vec3_fmt = " ".join([f64] * 3)
    lines = ["<?xml version='1.0'?>", "<MMM>"]
    name_attr = f" name='{_escape(motion.name)}'" if motion.name is not None else ""
    lines.append(f"\t<Motion{name_attr}>")
    if motion.model_file is not None:
        lines += ["\t\t<Model>", f"\t\t\t<File>{_escape(motion.model_file)}</File>", "\t\t</Model>"]
    if motion.height is not None or motion.mass is not None:
        lines.append("\t\t<ModelProcessorConfig type='Winter'>")
        if motion.height is not None:
            lines.append(f"\t\t\t<Height>{motion.height:g}</Height>")
        if motion.mass is not None:
            lines.append(f"\t\t\t<Mass>{motion.mass:g}</Mass>")
        lines.append("\t\t</ModelProcessorConfig>")
    lines.append("\t\t<JointOrder>")
    lines += [f"\t\t\t<Joint name='{_escape(n)}'/>" for n in motion.joint_names]
    lines += ["\t\t</JointOrder>", "\t\t<MotionFrames>"]
    angles = motion.joint_angles.astype(np.float64)
    for t in range(motion.num_frames):
        lines.append("\t\t\t<MotionFrame>")
        lines.append(f"\t\t\t\t<Timestep>{f64 % motion.timesteps[t]}</Timestep>")
        if motion.root_position is not None:
            lines.append(f"\t\t\t\t<RootPosition>{vec3_fmt % tuple(motion.root_position[t])}</RootPosition>")
        if motion.root_rotation is not None:
            lines.append(f"\t\t\t\t<RootRotation>{vec3_fmt % tuple(motion.root_rotation[t])}</RootRotation>")
        lines.append(f"\t\t\t\t<JointPosition>{joint_fmt % tuple(angles[t])}</JointPosition>")
        lines.append("\t\t\t</MotionFrame>")
    lines += ["\t\t</MotionFrames>", "\t</Motion>", "</MMM>", ""]
    return "\n".join(lines)


def write_mmm(motion: MMMMotion, path: str | Path, significant_digits: int | None = None) -> None:
    """Write a motion as an MMM file (see :func:`format_mmm`)."""
    Path(path).write_text(format_mmm(motion, significant_digits), encoding="utf-8")


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace("'", "&apos;")
