"""The documents ``analytic``, ``hill``, ``fit`` and ``validate`` return: the dicts the
command line prints with ``--json`` (they compare equal to ``json.loads`` of its
output), with a ``to_pandas()`` that gives their tables as DataFrames with units in
``df.attrs["units"]``. pandas is imported only by ``to_pandas``."""

from __future__ import annotations

from typing import Any


def _pandas(what: str) -> Any:
    try:
        import pandas
    except ImportError as e:
        raise ImportError(f"{what}.to_pandas needs pandas (pip install pandas): {e}") from e
    return pandas


class Analytic(dict):
    """What ``sedof.analytic`` returns: the document of ``sedof analytic --json``.

    A dict (equal to the CLI's JSON) with ``to_pandas()``.

    Examples
    --------
    >>> doc = sedof.analytic(kappa=0.09, d_pde_max=2200.0)
    >>> doc["inputs"]["kappa"], doc.to_pandas().loc["v_max", "unit"]
    (0.09, 'm/s')
    """

    UNITS = {
        "a": "N",
        "a_rel": "1",
        "b": "m/s",
        "c_h0": "1",
        "kappa_d_pde_max": "N·s/m",
        "maintenance_heat": "W",
        "v_max": "m/s",
        "kappa": "1",
        "f_ae_max": "N",
        "d_pde_max": "N·s/m",
        "r_pde": "1",
        "f_m0": "N",
    }
    """The unit of each number of the document (Eqs. 13-15, 22-25)."""

    def to_pandas(self) -> Any:
        """The document's numbers as a DataFrame.

        Returns
        -------
        pandas.DataFrame
            Indexed by quantity (``a``, ``b``, ``a_rel``, ``v_max``, ...; the inputs as
            ``inputs.kappa``, ...), with the columns ``value`` and ``unit``;
            ``df.attrs["units"]`` maps each quantity to its unit.

        Examples
        --------
        >>> sedof.analytic().to_pandas().loc["v_max", "value"]
        0.15
        """
        pd = _pandas("analytic")
        rows = {}
        for key, value in self.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                rows[key] = value
        for key, value in (self.get("inputs") or {}).items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                rows[f"inputs.{key}"] = value
        units = {k: self.UNITS.get(k.split(".")[-1], "") for k in rows}
        df = pd.DataFrame({"value": list(rows.values()), "unit": list(units.values())}, index=list(rows))
        df.index.name = "quantity"
        df.attrs["units"] = units
        return df


class Hill(dict):
    """What ``sedof.hill`` returns: the document of ``sedof hill --json``.

    A dict (equal to the CLI's JSON) with ``to_pandas()``: the steady states.

    Examples
    --------
    >>> doc = sedof.hill("isotonic-clamp", points=6, mode="isotonic")
    >>> round(doc["fit"]["a_rel"], 3), len(doc.to_pandas())
    (0.25, 6)
    """

    UNITS = {"f_m": "N", "v_m": "m/s", "kappa_eff": "1", "t": "s", "spread": "1"}
    """Units of the steady states' columns (``target`` is in N for ``isotonic`` points
    and in m/s for ``isovelocity`` ones)."""

    def to_pandas(self) -> Any:
        """The steady states as a DataFrame.

        Returns
        -------
        pandas.DataFrame
            One row per point of the sweeps: ``mode``, ``target``, ``f_m`` (N),
            ``v_m`` (m/s), ``kappa_eff``, ``settled``, ``t`` (s, the settle time),
            ``spread``, ``note``; ``df.attrs["units"]`` holds the units, and
            ``df.attrs["fit"]`` the fit of Eq. 10.

        Examples
        --------
        >>> df = sedof.hill("isotonic-clamp", points=6, mode="isotonic").to_pandas()
        >>> df.attrs["units"]["v_m"]
        'm/s'
        """
        pd = _pandas("hill")
        df = pd.DataFrame(list(self.get("points") or []))
        units = dict(self.UNITS)
        units["target"] = "N (isotonic) or m/s (isovelocity)"
        df.attrs["units"] = {c: units[c] for c in df.columns if c in units}
        df.attrs["fit"] = self.get("fit")
        return df


class Fit(dict):
    """What ``sedof.fit`` returns: the document of ``sedof fit --json``.

    A dict (equal to the CLI's JSON) with ``to_pandas("params")`` and
    ``to_pandas("records")``.

    Examples
    --------
    >>> doc = sedof.fit("scenarios/guenther2007", records, ["muscle.f_ae_max"])
    >>> doc.to_pandas().loc["muscle.f_ae_max", "std_error"] > 0
    True
    """

    def to_pandas(self, table: str = "params") -> Any:
        """One of the fit's tables as a DataFrame.

        Parameters
        ----------
        table : {"params", "records"}
            ``"params"``: one row per fitted parameter (indexed by its path: ``value``,
            ``std_error``, ``start``, ``lower``, ``upper``, ``at_bound``; each in the
            unit of its scenario field, docs/scenarios.md). ``"records"``: one row per
            record (indexed by file: ``kind``, ``points``, ``unit``, ``noise``,
            ``rms_before``, ``rms_after``, ``max_abs_after``).

        Returns
        -------
        pandas.DataFrame
            With ``df.attrs["units"]`` for the records' residuals (``{file: unit}``).

        Examples
        --------
        >>> doc.to_pandas().loc["muscle.f_ae_max", "value"] > 0   # doc = sedof.fit(...)
        True
        """
        pd = _pandas("fit")
        if table == "params":
            df = pd.DataFrame(list(self.get("params") or [])).set_index("path")
        elif table == "records":
            before = {r["file"]: r for r in self.get("before") or []}
            rows = []
            for r in self.get("after") or []:
                b = before.get(r["file"], {})
                rows.append({
                    "file": r["file"],
                    "kind": r.get("kind"),
                    "points": r.get("points"),
                    "unit": r.get("unit"),
                    "noise": r.get("noise"),
                    "rms_before": b.get("rms"),
                    "rms_after": r.get("rms"),
                    "max_abs_after": r.get("max_abs"),
                })
            df = pd.DataFrame(rows).set_index("file")
        else:
            raise ValueError(f'table = {table!r}: must be "params" or "records"')
        df.attrs["units"] = {r["file"]: r.get("unit") for r in self.get("after") or []}
        return df


class Validation(dict):
    """What ``sedof.validate`` returns: the document of ``sedof validate --json``.

    A dict (equal to the CLI's JSON) with ``to_pandas()``: one row per check.

    Examples
    --------
    >>> doc = sedof.validate()
    >>> doc["passed"], doc["total"] == len(doc.to_pandas())
    (True, True)
    """

    def to_pandas(self) -> Any:
        """The checks as a DataFrame.

        Returns
        -------
        pandas.DataFrame
            One row per check: ``group``, ``check`` (which names its unit),
            ``obtained``, ``expected``, ``tolerance``, ``pass``, ``tests``.

        Examples
        --------
        >>> sedof.validate().to_pandas()["pass"].all()
        True
        """
        pd = _pandas("validate")
        df = pd.DataFrame(list(self.get("checks") or []))
        df.attrs["units"] = {}
        return df
