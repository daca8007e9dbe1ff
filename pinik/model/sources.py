"""Robot descriptions: where they come from, how Pinocchio parses them, URDF checks and repairs.

Pinocchio parses URDF with urdfdom, which rejects a whole file for faults that
do not touch the kinematics (no robot name, an effort limit that is negative or
not a number, a ``<dynamics>`` element with a typo) and accepts some that do (a
link that is the child of two joints). This module reads the XML once with
:mod:`xml.etree.ElementTree` to catch the second kind before Pinocchio sees it,
to repair the first kind when urdfdom refuses the file, and to read the
``<mimic>`` tags that a model built without mimic support drops. Any exception
that escapes Pinocchio's parsers becomes an :class:`~pinik.core.errors.InvalidURDFError`
naming the source.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import pinocchio as pin

from pinik.core.errors import (
    InvalidArgumentError,
    InvalidURDFError,
    MissingDependencyError,
    MissingFileError,
    PinikWarning,
)
from pinik.model.mimic import MimicJoint

_FIRST_TAG = re.compile(r"<\s*([A-Za-z_][\w.:-]*)")
_OPTIONAL_ELEMENTS = ("dynamics", "safety_controller", "calibration")
_BOUNDED = ("revolute", "prismatic")


@dataclass(frozen=True)
class Repair:
    """What :func:`repair_urdf` changed.

    Attributes:
        notes: one line per fault that does not touch the kinematics.
        unlimited: bounded joints (revolute, prismatic) that had no ``<limit>``;
            they were given a zero range, so they may only be locked.
    """

    notes: tuple[str, ...] = ()
    unlimited: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.notes or self.unlimited)


def root_tag(text: str) -> str | None:
    """Name of the first element of an XML document (skipping declaration and comments)."""
    text = re.sub(r"<!--.*?-->", "", text[:20000], flags=re.S)
    text = re.sub(r"<[?!][^>]*>", "", text)
    match = _FIRST_TAG.search(text)
    return match.group(1).split(":")[-1] if match else None


def parse_urdf(text: str, label: str) -> ET.Element:
    """The ``<robot>`` element of URDF text, checked for faults urdfdom lets through.

    Raises:
        InvalidURDFError: the text is not well-formed XML, its root is not
            ``<robot>``, or a link is the child of more than one joint.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InvalidURDFError(label, f"not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise InvalidURDFError(label, f"the root element is <{root.tag}>, not <robot>")
    parents: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        child = joint.find("child")
        if child is not None:
            parents.setdefault(child.get("link", ""), []).append(joint.get("name", "?"))
    for link, joints in parents.items():
        if len(joints) > 1:
            raise InvalidURDFError(
                label,
                f"link {link!r} is the child of {len(joints)} joints ({', '.join(joints)}); "
                "a URDF is a tree, every link has at most one parent joint",
            )
    return root


def mimic_joints(root: ET.Element) -> tuple[MimicJoint, ...]:
    """The ``<mimic>`` tags of a URDF, in file order (urdfdom defaults: multiplier 1, offset 0)."""
    out = []
    for joint in root.findall("joint"):
        tag = joint.find("mimic")
        if tag is None or joint.get("type") not in ("revolute", "prismatic", "continuous"):
            continue
        try:
            multiplier = float(tag.get("multiplier", 1.0))
            offset = float(tag.get("offset", 0.0))
        except ValueError:
            continue  # urdfdom rejects the file; its message names the attribute
        out.append(MimicJoint(joint.get("name", ""), tag.get("joint", ""), multiplier, offset))
    return tuple(out)


def _number(value: str | None) -> float | None:
    try:
        x = float(value) if value is not None else None
    except ValueError:
        return None
    return x if x is not None and math.isfinite(x) else None


def repair_urdf(root: ET.Element) -> Repair:
    """Repair, in place, the faults of a URDF tree that do not touch the kinematics.

    Gives a nameless robot a name, makes effort and velocity limits non-negative
    numbers, drops ``<dynamics>``, ``<safety_controller>`` and ``<calibration>``
    elements with unreadable numbers, and gives a bounded joint without
    ``<limit>`` a zero range (reported in :attr:`Repair.unlimited`). Joint
    origins, axes, position limits and mimic tags are left as they are.
    """
    notes = []
    if not root.get("name"):
        root.set("name", "robot")
        notes.append("the <robot> element has no name")
    unlimited = []
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        limit = joint.find("limit")
        if limit is None and joint.get("type") in _BOUNDED:
            ET.SubElement(joint, "limit", lower="0", upper="0", effort="0", velocity="0")
            unlimited.append(name)
            continue
        if limit is not None:
            for key in ("effort", "velocity"):
                value = _number(limit.get(key))
                if value is None or value < 0.0:
                    fixed = abs(value) if value is not None else 0.0
                    problem = "missing" if limit.get(key) is None else repr(limit.get(key))
                    limit.set(key, repr(fixed))
                    notes.append(f"joint {name!r}: {key} limit {problem} set to {fixed:g}")
        for tag in _OPTIONAL_ELEMENTS:
            element = joint.find(tag)
            if element is None:
                continue
            bad = [k for k, v in element.attrib.items() if _number(v) is None]
            if bad:
                joint.remove(element)
                notes.append(f"joint {name!r}: <{tag}> {', '.join(bad)} is not a number; dropped")
    return Repair(tuple(notes), tuple(unlimited))


def expand_xacro(path: Path) -> str:
    """URDF text of a ``.xacro`` file, expanded with the optional ``xacro`` package.

    Raises:
        MissingDependencyError: ``xacro`` is not installed.
        InvalidURDFError: xacro cannot expand the file.
    """
    try:
        import xacro
    except ImportError:
        raise MissingDependencyError(
            f"{path} is a xacro file; expanding it needs the xacro package: "
            "pip install 'pinik[xacro]' (or pip install xacro), or pass the expanded URDF"
        ) from None
    try:
        return xacro.process_file(str(path)).toxml()
    except Exception as exc:  # xacro raises its own XacroException, NameError, IOError, ...
        reason = " ".join(str(exc).split())[:300] or type(exc).__name__
        raise InvalidURDFError(str(path), f"xacro cannot expand it: {reason}") from None


def looks_like_path(text: str) -> bool:
    """``text`` names a file, not a robot: it has a folder separator, or a file suffix."""
    separators = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    return any(s in text for s in separators) or text.startswith("~") or bool(Path(text).suffix)


def existing_file(path: str | os.PathLike[str], role: str = "") -> Path:
    """``path`` as a :class:`~pathlib.Path`, checked to be an existing file.

    Args:
        path: the file.
        role: what names it in messages (an option such as ``"--world"``).

    Raises:
        MissingFileError: there is no such file (the message offers a close name).
        InvalidArgumentError: ``path`` is a folder.
    """
    found = Path(path).expanduser()
    if found.is_file():
        return found
    if found.is_dir():
        lead = f"{role}: " if role else ""
        raise InvalidArgumentError(f"{lead}{path} is a folder, not a file")
    raise MissingFileError(path, role)


@dataclass(frozen=True)
class URDFSource:
    """Where a model came from, kept so geometry can be loaded later on demand."""

    label: str
    path: str | None = None
    text: str | None = None
    package_dirs: tuple[str, ...] = ()
    format: str = "urdf"
    """``"urdf"`` or ``"mjcf"`` (MuJoCo XML)."""

    def read_text(self) -> str:
        """The description's text (read from the file when the source is a path)."""
        if self.text is not None:
            return self.text
        if self.path is None:
            raise InvalidURDFError(self.label, "neither a file nor text")
        try:
            return Path(self.path).read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidURDFError(self.label, f"cannot read the file ({exc})") from None


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom prints its parse errors there)."""
    captured: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        yield captured
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield captured
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            captured.append(tmp.read().decode(errors="replace"))


def _reason(exc: BaseException, log: list[str]) -> str:
    """One line from an exception and what the C++ parser printed."""
    reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    detail = " ".join(" ".join(log).split())
    if detail:
        detail = detail.split(" at line ")[0]
        reason = f"{reason} ({detail})"
    return reason


@contextlib.contextmanager
def _file_of(src: URDFSource) -> Iterator[str]:
    """A file holding the description (a temporary one for text: the MJCF parser reads files)."""
    if src.path is not None and src.text is None:
        yield src.path
        return
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "model.xml")
        Path(path).write_text(src.read_text())
        yield path


def _parse(src: URDFSource) -> pin.Model:
    """Pinocchio's parser on ``src`` (no mimic coupling, fixed base), failures as our errors."""
    try:
        with _captured_stderr() as log:
            if src.format == "mjcf":
                with _file_of(src) as path:
                    return pin.buildModelFromMJCF(path)
            if src.text is not None:
                return pin.buildModelFromXML(src.text)
            return pin.buildModelFromUrdf(src.path)
    except Exception as exc:  # Boost.Python lets RuntimeError, ValueError, IndexError, ... through
        raise InvalidURDFError(src.label, _reason(exc, log)) from None


@dataclass(frozen=True)
class Description:
    """A parsed robot description: the full Pinocchio model and what the parser dropped.

    Attributes:
        model: the full model, built without mimic coupling (every joint has its own q).
        source: where it came from; holds the repaired text if the URDF was repaired.
        mimic: the URDF's ``<mimic>`` tags.
        unlimited: bounded joints that had no ``<limit>`` (usable only when locked).
    """

    model: pin.Model
    source: URDFSource
    mimic: tuple[MimicJoint, ...] = ()
    unlimited: tuple[str, ...] = ()


def read_description(src: URDFSource) -> Description:
    """Parse a URDF or MJCF source; repair URDF faults that do not touch the kinematics.

    A URDF that urdfdom rejects is inspected: if it only lacks a robot name, has
    unreadable effort or velocity limits or similar non-kinematic faults, they are
    repaired, a :class:`~pinik.core.errors.PinikWarning` names each one, and the model
    is built from the repaired text.

    Raises:
        InvalidURDFError: the description is malformed (the message says where and why).
    """
    if src.format == "mjcf":
        return Description(_parse(src), src)
    root = parse_urdf(src.read_text(), src.label)
    mimic = mimic_joints(root)
    try:
        return Description(_parse(src), src, mimic)
    except InvalidURDFError as exc:
        repair = repair_urdf(root)
        if not repair:
            raise
        fixed = replace(src, text=ET.tostring(root, encoding="unicode"))
        try:
            model = _parse(fixed)
        except InvalidURDFError:
            raise exc from None
    for note in repair.notes:
        warnings.warn(
            f"{src.label}: {note} (repaired; it does not touch the kinematics)",
            PinikWarning,
            stacklevel=3,
        )
    return Description(model, fixed, mimic, repair.unlimited)


def build_model(src: URDFSource) -> pin.Model:
    """Pinocchio model of a URDF or MJCF source with a fixed base (no free-flyer root joint)."""
    return read_description(src).model


def build_geometry(model: pin.Model, src: URDFSource | None, kind: str) -> pin.GeometryModel:
    """Visual or collision geometry of ``model`` from its description (empty without a source)."""
    if src is None:
        return pin.GeometryModel()
    gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    dirs = list(src.package_dirs)
    try:
        with _captured_stderr() as log:
            if src.format == "mjcf":
                with _file_of(src) as path:
                    return pin.buildGeomFromMJCF(model, path, gtype)
            if src.text is not None:
                return pin.buildGeomFromUrdfString(model, src.text, gtype, package_dirs=dirs)
            return pin.buildGeomFromUrdf(model, src.path, gtype, package_dirs=dirs)
    except Exception as exc:
        reason = _reason(exc, log)
        raise InvalidURDFError(src.label, f"cannot build {kind} geometry: {reason}") from None
