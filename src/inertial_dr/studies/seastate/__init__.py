"""Ship-mounted arms in sea states: the cells of an operability map ([`cells`][inertial_dr.studies.seastate.cells]), their scores
([`metrics`][inertial_dr.studies.seastate.metrics]), wave scatter diagrams and yearly operability ([`scatter`][inertial_dr.studies.seastate.scatter]), and the
study's outputs ([`report`][inertial_dr.studies.seastate.report]). [`inertial_dr.sweep.seastate.operability_map`][inertial_dr.sweep.seastate.operability_map] runs a map
locally or on Dask; ``inertial-dr seastate`` is its command."""
