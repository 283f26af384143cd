"""Material and piezo-stack data (thesis 2.6, 2.7, Appendix A), with sources.

Built-in materials are the thesis's "Aluminium 5000 series" (taken as 5083-O), 7075-T6 and a
spring steel; the built-in actuator is the PSt 150/10x10/20 multilayer stack of Appendix A.
Users add their own from TOML (:func:`load_materials_toml`).

Stack stiffness and free stroke default to the thesis's values (25 N/um from 2.6, and the free
stroke implied by the load line of Fig. 2.21). The spec notes that 25 N/um is low for a
10 x 10 x 18 mm multilayer stack (Y33 = 5.5e10 Pa would give about 300 N/um for solid ceramic):
both are parameters, not facts.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .._errors import ParameterError
from .._frozen import frozen
from .._toml import check_keys, read_toml
from .._validate import check_positive, check_range

__all__ = [
    "MATERIALS",
    "STACKS",
    "Material",
    "StackActuator",
    "get_material",
    "get_stack",
    "load_materials_toml",
]


@frozen
class Material:
    """An isotropic linear-elastic material.

    Attributes
    ----------
    name : str
        Key of the material (``"al5083"``, ...).
    youngs_modulus : float
        E in Pa.
    poisson_ratio : float
        nu, dimensionless.
    density : float
        rho in kg/m^3.
    yield_strength : float
        0.2 % proof stress in Pa; the allowable stress is this over the safety factor.
    source : str
        Where the values come from.
    """

    name: str
    youngs_modulus: float
    poisson_ratio: float
    density: float
    yield_strength: float
    source: str = ""

    def __post_init__(self) -> None:
        check_positive(f"{self.name}.youngs_modulus", self.youngs_modulus, unit="Pa")
        check_range(f"{self.name}.poisson_ratio", self.poisson_ratio, 0.0, 0.5, high_open=True)
        check_positive(f"{self.name}.density", self.density, unit="kg/m^3")
        check_positive(f"{self.name}.yield_strength", self.yield_strength, unit="Pa")

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) in Pa."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    def replace(self, **changes: object) -> Material:
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes
            New values of fields, by name (SI units); validated again.

        Returns
        -------
        Material
            A new object; this one is unchanged.
        """
        return dataclasses.replace(self, **changes)


@frozen
class StackActuator:
    """A multilayer piezo stack seen as a force source with internal stiffness (load line).

    Attributes
    ----------
    name : str
        Key of the stack (``"pst150-10x10-20"``, ...).
    length, width, depth : float
        Active length along the stroke and cross-section, m.
    free_stroke : float
        Unloaded elongation at ``max_voltage``, m.
    stiffness : float
        Axial stiffness K_pzt, N/m.
    min_voltage, max_voltage : float
        Allowed drive range, V.
    d33 : float
        Piezoelectric charge constant of the ceramic, m/V (C/N).
    d31 : float
        Transverse charge constant (negative), m/V.
    youngs_modulus_33 : float
        Y33^E of the ceramic, Pa.
    density : float
        kg/m^3.
    source : str
        Where the values come from.
    """

    name: str
    length: float
    width: float
    depth: float
    free_stroke: float
    stiffness: float
    min_voltage: float
    max_voltage: float
    d33: float
    d31: float
    youngs_modulus_33: float
    density: float
    source: str = ""

    def __post_init__(self) -> None:
        for field in ("length", "width", "depth", "free_stroke", "stiffness", "d33",
                      "youngs_modulus_33", "density"):
            check_positive(f"{self.name}.{field}", getattr(self, field))
        if not self.max_voltage > self.min_voltage:
            raise ParameterError(f"{self.name}.max_voltage", self.max_voltage,
                                 f"> min_voltage = {self.min_voltage:g} V", unit="V")

    @property
    def blocked_force(self) -> float:
        """F_b = K_pzt * free stroke, N (at ``max_voltage``)."""
        return self.stiffness * self.free_stroke

    @property
    def mass(self) -> float:
        """Stack mass in kg from its size and density."""
        return self.density * self.length * self.width * self.depth

    @property
    def voltage_range(self) -> float:
        """max_voltage - min_voltage, V."""
        return self.max_voltage - self.min_voltage

    def replace(self, **changes: object) -> StackActuator:
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes
            New values of fields, by name (SI units); validated again.

        Returns
        -------
        StackActuator
            A new object; this one is unchanged.
        """
        return dataclasses.replace(self, **changes)


MATERIALS: dict[str, Material] = {
    "al5083": Material(
        name="al5083",
        youngs_modulus=70.3e9,
        poisson_ratio=0.33,
        density=2660.0,
        yield_strength=145e6,
        source="Aluminium 5083-O: ASM Handbook Vol. 2 (1990); MatWeb 5083-O. "
        "The thesis's 'Aluminium 5000 series' (3.2).",
    ),
    "al7075": Material(
        name="al7075",
        youngs_modulus=71.7e9,
        poisson_ratio=0.33,
        density=2810.0,
        yield_strength=503e6,
        source="Aluminium 7075-T6: ASM Handbook Vol. 2 (1990); MatWeb 7075-T6.",
    ),
    "spring-steel": Material(
        name="spring-steel",
        youngs_modulus=205e9,
        poisson_ratio=0.29,
        density=7850.0,
        yield_strength=1100e6,
        source="Spring steel 50CrV4 (AISI 6150), quenched and tempered: EN 10089; MatWeb.",
    ),
}

STACKS: dict[str, StackActuator] = {
    "pst150-10x10-20": StackActuator(
        name="pst150-10x10-20",
        length=18e-3,
        width=10e-3,
        depth=10e-3,
        free_stroke=28.3e-6,
        stiffness=25e6,
        min_voltage=0.0,
        max_voltage=150.0,
        d33=640e-12,
        d31=-290e-12,
        youngs_modulus_33=5.5e10,
        density=8000.0,
        source="PSt 150/10x10/20, thesis Appendix A (HS/HT ceramic: d33, d31, Y33, density); "
        "K_pzt = 25 N/um from thesis 2.6; free stroke 28.3 um at 150 V is the load line "
        "of Fig. 2.21 (27 um at K_in = 1.196 N/um: 27 * (25 + 1.196) / 25).",
    ),
}


def get_material(name: str) -> Material:
    """Return a built-in material by name.

    Parameters
    ----------
    name : str
        One of :data:`MATERIALS`.

    Returns
    -------
    Material

    Raises
    ------
    ParameterError
        An unknown name (the message lists the known ones).
    """
    try:
        return MATERIALS[name]
    except KeyError:
        raise ParameterError("material", name, "one of: " + ", ".join(MATERIALS)) from None


def get_stack(name: str) -> StackActuator:
    """Return a built-in piezo stack by name.

    Parameters
    ----------
    name : str
        One of :data:`STACKS`.

    Returns
    -------
    StackActuator

    Raises
    ------
    ParameterError
        An unknown name (the message lists the known ones).
    """
    try:
        return STACKS[name]
    except KeyError:
        raise ParameterError("stack", name, "one of: " + ", ".join(STACKS)) from None


def load_materials_toml(path: str | Path) -> tuple[dict[str, Material], dict[str, StackActuator]]:
    """Read user materials and stacks from TOML.

    The file holds ``[material.NAME]`` tables with the fields of :class:`Material` and
    ``[stack.NAME]`` tables with the fields of :class:`StackActuator`, all in SI units.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.

    Returns
    -------
    materials : dict of str to Material
        By table name.
    stacks : dict of str to StackActuator
        By table name.

    Raises
    ------
    ParameterError
        A missing or malformed file, an unknown table or field, a missing field, or a value
        out of range (the message names the file and the field).
    """
    doc = read_toml(path, name="materials file", tables=("material", "stack"))
    mats = {}
    for name, fields in doc.get("material", {}).items():
        mats[name] = _build(Material, name, fields, path)
    stacks = {}
    for name, fields in doc.get("stack", {}).items():
        stacks[name] = _build(StackActuator, name, fields, path)
    return mats, stacks


def _build(cls: type, name: str, fields: dict, path: str | Path):
    allowed = {f.name for f in dataclasses.fields(cls)} - {"name"}
    check_keys(f"{path}: [{name}]", fields, allowed)
    missing = [f.name for f in dataclasses.fields(cls)
               if f.name not in fields and f.name != "name" and f.default is dataclasses.MISSING]
    if missing:
        raise ParameterError(f"{path}: [{name}]", "missing " + ", ".join(missing), "all fields given")
    return cls(name=name, **fields)
