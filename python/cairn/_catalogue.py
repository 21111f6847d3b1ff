"""The catalogue of one snapshot (analysis/catalogue.hpp) as column arrays and DataFrames.

The tables are parsed from the library's own CSV text (the text `cairn analyze` writes,
analysis/catalogue_io.cpp): every number there is the shortest form that reads back
exactly, so the arrays equal the CLI's catalogue to the last bit and no column is
defined twice. Only the column types are stated here: integer and text columns by
name, every other column float64 (NaN for an empty cell).
"""

import numpy as np

from . import _cairn

# Integer columns (int64) and text columns (object arrays of str), per table.
_INTEGER = {
    "aggregates": {"aggregate_id", "n_particles", "system_id"},
    "systems": {"system_id", "multiplicity", "primary_id", "n_rejections"},
    "binaries": {"system_id", "primary_id", "secondary_id", "bouncing"},
    "orbits": {"system_id", "level", "primary_id", "secondary_id"},
    "summary": {"step", "n_particles_total", "n_aggregates", "n_planetesimals", "n_systems",
                "n_multiple_systems", "n_bouncing_pairs", "min_particles", "hill_cut_applied"},
}
_TEXT = {
    "aggregates": {"rotation_mode", "shape_class", "spin_state"},
    "systems": {"member_ids", "architecture", "structure", "bouncing_groups", "rejections"},
    "binaries": {"category", "primary_members", "secondary_members", "orbit_flags"},
    "orbits": {"primary_members", "secondary_members", "category", "orbit_flags"},
    "summary": {"pair_order", "stability_test", "frame", "contacts_source", "code_version", "hill_cut",
                "planetesimal_criterion", "persistence"},
}


def _float_cell(cell):
    return float(cell) if cell else np.nan


def parse_table(table, text):
    """Column arrays of one catalogue CSV table (its text as `cairn analyze` writes it):
    a dict column name -> numpy array, in the file's column order."""
    lines = text.splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    for k, row in enumerate(rows):
        if len(row) != len(header):
            raise ValueError(f"{table}.csv line {k + 2}: {len(row)} cells, header has {len(header)}")
    columns = {}
    for j, name in enumerate(header):
        cells = [row[j] for row in rows]
        if name in _TEXT[table]:
            columns[name] = np.array(cells, dtype=object)
        elif name in _INTEGER[table]:
            columns[name] = np.array([int(c) for c in cells], dtype=np.int64)
        else:
            columns[name] = np.array([_float_cell(c) for c in cells], dtype=np.float64)
    return columns


def _pandas():
    try:
        import pandas
    except ImportError:
        raise ImportError("DataFrames need pandas (Debian: apt-get install python3-pandas); "
                          "the tables are also available as column arrays (Catalogue.tables)") from None
    return pandas


class Catalogue:
    """The catalogue of one snapshot, as `cairn analyze` computes and writes it.

    Tables (dicts of column arrays, the CSV columns of `cairn analyze`, same names and
    units): aggregates (planetesimals), systems, binaries, orbits, summary (one row).
    dataframe(name) / dataframes(): the same as pandas DataFrames (pandas optional).
    csv(name): the table's CSV text; write(dir): every file of `cairn analyze --out dir`.

    Per particle: particle_id, particle_aggregate; per aggregate (all of them):
    aggregate_n_particles, aggregate_mass_kg. hierarchy: the bound hierarchy (as
    cairn.hierarchy returns it) over bodies (the planetesimals as point masses).
    """

    def __init__(self, native):
        self._native = native
        self._tables = {}

    def __getattr__(self, name):
        # time_s, step, frame, contacts_source, n_particles, cloud, params, particle_id,
        # particle_aggregate, aggregate_n_particles, aggregate_mass_kg, largest_mass_kg,
        # hierarchy, bodies: from the C++ catalogue.
        if name.startswith("__") or name == "_native":
            raise AttributeError(name)
        return getattr(self._native, name)

    def __repr__(self):
        return (f"<cairn.Catalogue t = {self.time_s!r} s, {self.n_particles} particles, "
                f"{len(self.aggregate_mass_kg)} aggregates, {len(self.aggregates['aggregate_id'])} "
                f"planetesimals, {len(self.systems['system_id'])} systems>")

    def csv(self, table):
        """The table's CSV text, byte for byte what `cairn analyze` writes."""
        return self._native.csv(table)

    def table(self, name):
        """One table as a dict of column arrays."""
        if name not in self._tables:
            self._tables[name] = parse_table(name, self._native.csv(name))
        return self._tables[name]

    @property
    def tables(self):
        return {name: self.table(name) for name in _cairn.CATALOGUE_TABLES}

    aggregates = property(lambda self: self.table("aggregates"), doc="planetesimals (aggregates.csv)")
    systems = property(lambda self: self.table("systems"), doc="bound systems (systems.csv)")
    binaries = property(lambda self: self.table("binaries"), doc="binaries (binaries.csv)")
    orbits = property(lambda self: self.table("orbits"), doc="every mutual orbit (orbits.csv)")
    summary = property(lambda self: self.table("summary"), doc="one row (summary.csv)")

    def dataframe(self, name):
        """One table as a pandas DataFrame (needs pandas)."""
        return _pandas().DataFrame(self.table(name))

    def dataframes(self):
        """Every table as a pandas DataFrame, by name."""
        pandas = _pandas()
        return {name: pandas.DataFrame(self.table(name)) for name in _cairn.CATALOGUE_TABLES}

    def write(self, dir):
        """Writes aggregates.csv, systems.csv, binaries.csv, orbits.csv, summary.csv and
        catalogue.h5 into dir, as `cairn analyze SNAPSHOT --out dir`."""
        self._native.write(dir)


def analyze(snapshot, *, cloud_mass_kg=None, a_sun_m=None, reference_axis=None, min_particles=10,
            contact_tolerance=1.0e-2, hill_factor=1.0, bulk_density_kg_m3=660.0,
            max_multiplicity=None, check_stability=True, contacts=None):
    """The catalogue of one snapshot: what `cairn analyze SNAPSHOT` computes (the same
    library function, analysis/catalogue.hpp analyze_snapshot), equal to the last bit.

    snapshot: a cairn.Snapshot, or a file path (read with cairn.read).
    cloud_mass_kg, a_sun_m (metres), reference_axis (3,): override the snapshot's /cloud
    group (required when it has none). min_particles, contact_tolerance, hill_factor,
    bulk_density_kg_m3, max_multiplicity, check_stability: as the CLI flags
    (--a-sun-au X is a_sun_m = X * cairn.AU_m). contacts: (M, 2) contact pairs to use
    instead of the geometric search; by default a PKDGRAV contact sidecar when the file
    had one, as the CLI does.
    """
    if not isinstance(snapshot, _cairn.Snapshot):
        snapshot = _cairn.read(str(snapshot))
    native = _cairn._analyze(snapshot, cloud_mass_kg, a_sun_m, reference_axis, min_particles,
                             contact_tolerance, hill_factor, bulk_density_kg_m3, max_multiplicity,
                             check_stability, contacts)
    return Catalogue(native)
