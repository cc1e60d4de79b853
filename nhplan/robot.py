r"""URDF -> Pinocchio: the robot model at the bottom of the house.

:func:`load_robot` reads a URDF (parsed and validated by :mod:`nhplan.urdf_model`), builds a
Pinocchio model with a chosen root joint and returns a :class:`Robot`, a read-only bundle of
the model, a private Pinocchio ``Data`` workspace and the parsed URDF. Everything the
constraint layer needs from the multibody comes from here: the joint-space inertia matrix
:math:`M(q_{pin})` (``crba``, symmetrised), the kinetic energy and frame placements.

Root joints:

* ``"planar"``: a Pinocchio planar joint, ``q_pin = (x, y, cos th, sin th, ...)``,
  ``v_pin = (vx, vy, omega, ...)`` with the linear velocity in the *body* frame (wheeled bases);
* ``"free_flyer"``: ``q_pin = (p, quat_xyzw, ...)``, ``v_pin = (R^T v, R^T w, ...)`` in the body
  frame (the rolling ball);
* ``"fixed"``: the URDF root link is welded to the world (manipulators).

A URDF path may name a file of example-robot-data as ``erd:SUBPATH`` (or
``example-robot-data:SUBPATH``), e.g. ``erd:tiago_description/robots/tiago_no_hand.urdf``.
``package://`` mesh paths are resolved against the user's ``package_dirs``, then
``ROS_PACKAGE_PATH``, then the URDF's ancestor directories and example-robot-data's ``share``
directory. Meshes that do not resolve are not fatal (one :class:`~nhplan.exceptions.MeshWarning`
line); published files' other quirks are handled in :mod:`nhplan.urdf_source`.
"""

from __future__ import annotations

import functools
import os
import pathlib
import re

import numpy as np
import pinocchio as pin

from .exceptions import FrameNotFound, InputError, ModelError

ROOTS = ("fixed", "planar", "free_flyer")
ERD_PREFIXES = ("erd:", "example-robot-data:")

#: relative tolerance of the "mass matrix is constant" test
CONSTANT_RTOL = 1e-12


def _erd_share_dir() -> pathlib.Path | None:
    """Directory that holds ``example-robot-data/robots`` (the package dir of its meshes)."""
    try:
        from example_robot_data.robots_loader import getModelPath

        robots = pathlib.Path(getModelPath("tiago_description")).resolve()
    except Exception:  # noqa: BLE001 -- example-robot-data absent or broken: no extra dir
        return None
    return robots.parent.parent


def resolve_urdf_path(path: str | os.PathLike) -> pathlib.Path:
    """Turn a user path (file or ``erd:SUBPATH``) into an existing file path.

    Raises:
        ModelError: the file does not exist (the message names it).
    """
    text = str(path)
    for prefix in ERD_PREFIXES:
        if text.startswith(prefix):
            sub = text[len(prefix) :].lstrip("/")
            share = _erd_share_dir()
            if share is None:
                raise ModelError(text, "example-robot-data is not installed")
            candidate = share / "example-robot-data" / "robots" / sub
            if not candidate.is_file():
                raise ModelError(text, f"no such file in example-robot-data ({candidate})")
            return candidate
    candidate = pathlib.Path(text).expanduser()
    if not candidate.exists():
        raise ModelError(text, "URDF file not found")
    if not candidate.is_file():
        raise ModelError(text, "expected a URDF file, found a directory")
    return candidate.resolve()


def package_search_dirs(path: pathlib.Path, text: str, user_dirs=()) -> list[str]:
    """Directories in which ``package://NAME/...`` of the URDF ``path`` (its ``text``)
    resolves to ``DIR/NAME/...``, in order: the user's (checked, absolute) and
    ``ROS_PACKAGE_PATH``'s (:func:`nhplan.urdf_source.search_dirs`) first, then the URDF's
    ancestors and example-robot-data. The one lookup of :func:`load_robot` and of
    :func:`nhplan.bundle.pack_robot` (what a cluster worker is sent)."""
    from .urdf_source import search_dirs

    names = set(re.findall(r"package://([^/\"'\s]+)/", text))
    dirs: list[str] = search_dirs(user_dirs, names)
    ancestors = [path.parent, *path.parent.parents]
    for name in sorted(names):
        for anc in ancestors:
            if anc.name == name and str(anc.parent) not in dirs:
                dirs.append(str(anc.parent))
                break
            if (anc / name).is_dir() and str(anc) not in dirs:
                dirs.append(str(anc))
                break
    share = _erd_share_dir()
    if share is not None and str(share) not in dirs:
        dirs.append(str(share))
    if str(path.parent) not in dirs:
        dirs.append(str(path.parent))
    return dirs


def not_found(source: str, name: str, available: list[str], what: str) -> FrameNotFound:
    """:class:`FrameNotFound` for ``name``, naming the nearest valid names (as a misspelt YAML
    key names the nearest key) and listing them all."""
    from .config.yaml_io import did_you_mean

    hint = did_you_mean(name, available, n=3)
    return FrameNotFound(source, name, available, what=what, hint=hint)


def _root_joint(root: str):
    if root == "planar":
        return pin.JointModelPlanar()
    if root == "free_flyer":
        return pin.JointModelFreeFlyer()
    return None


class Robot:
    r"""A URDF robot as a Pinocchio model (built once, read-only) plus a private workspace.

    Attributes:
        path: the URDF file.
        model: the ``pin.Model`` (do not modify).
        package_dirs: directories used to resolve ``package://`` paths.
        root: ``"planar"``, ``"free_flyer"`` or ``"fixed"``.
        urdf: the parsed :class:`~nhplan.urdf_model.UrdfModel` (wheel geometry, joint origins).
        root_link: name of the URDF's root link.
        data: a ``pin.Data`` scratch workspace for this model (not thread-safe; systems use it).
    """

    def __init__(
        self,
        path: pathlib.Path,
        model: pin.Model,
        urdf,
        root: str,
        package_dirs: list[str],
        source: str | None = None,
        xml: str | None = None,
        user_package_dirs=(),
        missing_meshes=(),
    ):
        self.path = path
        self.xml = xml  # the text Pinocchio reads when it differs from the file (urdf_source)
        self.user_package_dirs = tuple(user_package_dirs)
        #: ``(link, kind, filename, where searched)`` of each mesh that does not resolve
        self.missing_meshes = list(missing_meshes)
        self.model = model
        self.urdf = urdf
        self.root = root
        self.package_dirs = list(package_dirs)
        self.source = source if source is not None else str(path)
        self.data = model.createData()  # scratch workspace (Pinocchio's Model/Data split)
        children = {j.child for j in urdf.robot.joints}
        roots = [link.name for link in urdf.robot.links if link.name not in children]
        self.root_link = roots[0] if roots else urdf.robot.links[0].name

    def __reduce__(self):
        # Rebuild from the file (Pinocchio data and URDF objects need not pickle): batch workers.
        return (load_robot, (self.source, self.root, self.user_package_dirs or None))

    def __repr__(self) -> str:
        return (
            f"Robot({str(self.path)!r}, root={self.root!r}, nq={self.model.nq}, nv={self.model.nv})"
        )

    # -- geometry (lazy: loading meshes is slow and only the viewer needs it) ----------------
    @functools.cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry for Meshcat, meshes resolved (``package://`` included)."""
        return self._geometry(pin.GeometryType.VISUAL)

    @functools.cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry (meshes resolved)."""
        return self._geometry(pin.GeometryType.COLLISION)

    def _geometry(self, kind) -> pin.GeometryModel:
        try:
            if self.xml is not None:
                return pin.buildGeomFromUrdfString(
                    self.model, self.xml, kind, package_dirs=self.package_dirs
                )
            return pin.buildGeomFromUrdf(
                self.model, str(self.path), kind, package_dirs=self.package_dirs
            )
        except (ValueError, RuntimeError, OSError) as exc:
            raise ModelError(self.source, f"cannot load geometry: {exc}") from exc

    # -- names ----------------------------------------------------------------------------
    @property
    def joint_names(self) -> list[str]:
        """Names of Pinocchio's joints (without ``universe``)."""
        return list(self.model.names)[1:]

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; :class:`FrameNotFound` (listing the frames) if absent."""
        if not self.model.existFrame(name):
            raise not_found(self.source, name, self.frame_names, "frame")
        return self.model.getFrameId(name)

    def joint_id(self, name: str) -> int:
        """Index of joint ``name`` in Pinocchio's model; :class:`FrameNotFound` if absent."""
        if not self.model.existJointName(name):
            raise not_found(self.source, name, self.joint_names, "joint")
        return self.model.getJointId(name)

    # -- dynamics -------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration."""
        return pin.neutral(self.model)

    def _crba(self, q_pin: np.ndarray) -> np.ndarray:
        M = pin.crba(self.model, self.data, np.asarray(q_pin, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def mass_matrix(self, q_pin: np.ndarray) -> np.ndarray:
        r"""Joint-space inertia :math:`M(q_{pin})`, ``(nv, nv)``, Pinocchio's velocity coordinates.

        Composite rigid body algorithm, symmetrised from its upper triangle. (A system caches
        it when it is constant over the configurations the system reaches:
        :meth:`constant_mass_matrix`.)
        """
        return self._crba(q_pin)

    def constant_mass_matrix(self, configurations) -> np.ndarray | None:
        r"""``M`` at the first configuration (read-only) when ``crba`` gives the same matrix,
        within ``CONSTANT_RTOL`` relative to its largest entry, at every one of
        ``configurations``; else None. The one "is M constant" test of nhplan."""
        first, *rest = configurations
        M0 = self._crba(first)
        scale = max(1.0, float(np.abs(M0).max()))
        for q in rest:
            if np.abs(self._crba(q) - M0).max() > CONSTANT_RTOL * scale:
                return None
        M0.setflags(write=False)
        return M0

    def kinetic_energy(self, q_pin: np.ndarray, v_pin: np.ndarray) -> float:
        """Kinetic energy [J] of the whole multibody (Pinocchio's ``computeKineticEnergy``)."""
        return float(
            pin.computeKineticEnergy(
                self.model, self.data, np.asarray(q_pin, float), np.asarray(v_pin, float)
            )
        )

    def frame_placement(self, q_pin: np.ndarray, frame: str | int) -> pin.SE3:
        """World placement of a frame (name or index) at ``q_pin`` (a copy)."""
        fid = self.frame_id(frame) if isinstance(frame, str) else int(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q_pin, float))
        return pin.SE3(self.data.oMf[fid])

    def random_configurations(self, count: int, seed: int = 0) -> np.ndarray:
        """``count`` seeded configurations ``integrate(neutral, v)``, ``v ~ N(0, 1)``."""
        rng = np.random.default_rng(seed)
        q0 = self.neutral()
        return np.array(
            [pin.integrate(self.model, q0, rng.normal(size=self.model.nv)) for _ in range(count)]
        )

    @functools.cached_property
    def mass_matrix_is_constant(self) -> bool:
        r"""True when ``M`` is the same (:meth:`constant_mass_matrix`) at the neutral and 6
        seeded random configurations: e.g. a free-flying single rigid body, or a planar base
        whose wheels are axisymmetric."""
        configurations = [self.neutral(), *self.random_configurations(6, seed=12345)]
        return self.constant_mass_matrix(configurations) is not None

    @property
    def total_mass(self) -> float:
        """Total mass [kg] of the model."""
        return float(sum(inertia.mass for inertia in self.model.inertias))


def load_robot(path: str | os.PathLike, root: str = "fixed", package_dirs=None) -> Robot:
    """Load a URDF as a :class:`Robot` with the given root joint.

    Args:
        path: URDF file, or ``erd:SUBPATH`` for a file of example-robot-data.
        root: ``"fixed"``, ``"planar"`` or ``"free_flyer"``.
        package_dirs: directories where ``package://NAME/...`` is looked up first (each
            holds ``NAME/`` or is it; ``ROS_PACKAGE_PATH`` is searched next).

    Warns:
        MeshWarning: meshes that do not resolve (one line naming each link and file).

    Raises:
        ModelError: missing file, malformed XML, invalid URDF, or a model Pinocchio rejects;
            the message names the file. ``UnexpandedXacro`` (a subclass) for xacro.
        InputError: unknown ``root``.
    """
    if root not in ROOTS:
        raise InputError(f"root must be one of {', '.join(ROOTS)}; found {root!r}")
    source = str(path)
    file = resolve_urdf_path(path)
    try:
        text = file.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(source, f"cannot read the file: {exc}") from exc

    from .urdf_model import parse_urdf
    from .urdf_source import (
        check_joint_limits,
        check_not_xacro,
        check_package_dirs,
        check_tree,
        deduplicate_materials,
        missing_meshes,
        warn_missing_meshes,
    )

    user_dirs = check_package_dirs(package_dirs, source)
    root_element = check_not_xacro(text, source)
    if root_element.tag != "robot":
        raise ModelError(
            source, f"not a URDF: expected a <robot> root element, found <{root_element.tag}>"
        )
    check_tree(root_element, source)
    check_joint_limits(root_element, source)
    xml = deduplicate_materials(root_element, source)
    urdf = parse_urdf(root_element, source)  # the tree Pinocchio reads (repeats dropped)
    check_inertials(urdf, source)
    package_dirs = package_search_dirs(file, text, user_dirs)
    missing = missing_meshes(urdf, file, package_dirs)
    warn_missing_meshes(missing, source, package_dirs)

    joint = _root_joint(root)
    try:
        if xml is not None:
            model = (
                pin.buildModelFromXML(xml) if joint is None else pin.buildModelFromXML(xml, joint)
            )
        elif joint is None:
            model = pin.buildModelFromUrdf(str(file))
        else:
            model = pin.buildModelFromUrdf(str(file), joint)
    except (ValueError, RuntimeError) as exc:
        raise ModelError(source, f"Pinocchio cannot build the model: {exc}") from exc
    if not sum(inertia.mass for inertia in model.inertias) > 0.0:
        raise ModelError(source, "the model has no mass (no <inertial> elements)")
    check_bodies(model, urdf, source)
    return Robot(
        file, model, urdf, root, package_dirs, source=source, xml=xml,
        user_package_dirs=user_dirs, missing_meshes=missing,
    )  # fmt: skip


# -- physical validity of the inertias ---------------------------------------------------------
def check_inertials(urdf, source: str) -> None:
    r"""Every ``<inertial>`` of the URDF: finite numbers, mass :math:`\ge 0` [kg], no inertia
    tensor without mass.

    A link may be massless (ROS footprint links, ``<mass value="0"/>`` with a zero tensor)
    and a light link fixed to another may carry a slightly indefinite tensor (TIAGo's
    antennas): what matters is each moving body after fixed joints are merged, which
    :func:`check_bodies` checks.

    Raises:
        ModelError: naming the file and the link.
    """
    for link in urdf.robot.links:
        inertial = link.inertial
        if inertial is None:
            continue
        mass = inertial.mass
        where = f"link {link.name!r}: <inertial>"
        if mass is None or not np.isfinite(mass):
            raise ModelError(source, f"{where} mass is {mass}; expected a finite number >= 0 [kg]")
        if mass < 0.0:
            raise ModelError(source, f"{where} mass is {mass:g} kg; expected a mass >= 0 [kg]")
        inertia = np.asarray(inertial.inertia if inertial.inertia is not None else 0.0, float)
        if not np.all(np.isfinite(inertia)):
            raise ModelError(source, f"{where} inertia has non-finite entries: {inertia.tolist()}")
        if mass == 0.0 and np.abs(inertia).max(initial=0.0) > 0.0:
            raise ModelError(
                source,
                f"{where} mass is 0 kg but its inertia tensor is not zero; expected a mass > 0 "
                "for a body with inertia (or a zero tensor for a massless link)",
            )


def check_bodies(model: pin.Model, urdf, source: str) -> None:
    r"""The bodies that joints move (fixed links merged, as Pinocchio builds them) are
    physical, so that ``M(q)`` and ``F = G^T M G`` of eq. (10) are positive (semi-)definite:

    * each body's rotational inertia about its centre of mass is positive semi-definite
      (a negative eigenvalue [kg m^2] is refused, naming the URDF link that carries it);
    * every joint moves some mass (the links it carries, its subtree, weigh > 0 kg).

    A massless body is allowed when the links it carries have mass (a massless arm base on
    a planar root, a dummy link between two joints). ``M`` over all of Pinocchio's joints is
    not required to be definite: a root joint can duplicate an arm joint (the 3R arm on a
    planar root), and only ``F`` on the system's controls matters.

    Raises:
        ModelError: naming the file, the link and the joint that moves it.
    """
    child = {j.name: j.child for j in urdf.robot.joints}
    children = {j.child for j in urdf.robot.joints}
    roots = [link.name for link in urdf.robot.links if link.name not in children]

    def link_of(j: int) -> str:
        return child.get(model.names[j], roots[0] if roots else "?")

    subtree = [0.0] * model.njoints
    for j in range(model.njoints - 1, 0, -1):
        subtree[j] += float(model.inertias[j].mass)
        subtree[model.parents[j]] += subtree[j]
    for j in range(1, model.njoints):
        link = link_of(j)
        where = f"link {link!r} (the body moved by joint {model.names[j]!r}, fixed links merged)"
        if not subtree[j] > 0.0:
            raise ModelError(
                source,
                f"{where} and the links it carries have mass 0 kg; expected a moving body with "
                "mass > 0 [kg] (an <inertial> with a positive <mass>)",
            )
        inertia = np.asarray(model.inertias[j].inertia, dtype=float)
        eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if eig.min() < -1e-12 * max(1.0, float(np.abs(eig).max())):
            culprits = [
                f"{n!r} (eigenvalues {np.array2string(e, precision=4)})"
                for n, e in _merged_tensors(urdf, link)
                if e.min() < 0.0
            ]
            blame = f"; indefinite <inertia> in link {', '.join(culprits)}" if culprits else ""
            raise ModelError(
                source,
                f"{where} has a rotational inertia about its centre of mass that is not "
                f"positive definite (eigenvalues {np.array2string(eig, precision=4)} kg m^2)"
                f"{blame}; expected a symmetric positive-definite tensor",
            )


def _merged_tensors(urdf, link: str):
    """``(name, eigenvalues)`` of the inertia tensors of ``link`` and the links fixed to it."""
    out, todo = [], [link]
    while todo:
        name = todo.pop()
        element = urdf.link_map.get(name)
        if element is not None and element.inertial is not None:
            tensor = np.asarray(element.inertial.inertia, dtype=float)
            out.append((name, np.linalg.eigvalsh(0.5 * (tensor + tensor.T))))
        todo += [j.child for j in urdf.robot.joints if j.parent == name and j.type == "fixed"]
    return out
