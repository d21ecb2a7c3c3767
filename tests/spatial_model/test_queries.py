"""ModelIndex's remembered regions answer as the regions themselves do."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from common.records import Region, SpatialModel
from services.spatial_model.queries import REGIONS_AT_KEPT, ModelIndex
from services.spatial_model.regions import region_of

_point = st.tuples(st.floats(-6.0, 6.0), st.floats(-6.0, 6.0))


@settings(max_examples=60, deadline=None)
@given(st.lists(_point, min_size=1, max_size=40))
def test_region_of_answers_as_the_regions_do_however_often_asked(
    points: list[tuple[float, float]],
) -> None:
    regions = [
        Region(x=0.0, y=0.0, r=2.0),
        Region(x=1.5, y=0.0, r=2.0),
        Region(x=-4.0, y=3.0, r=1.5),
    ]
    index = ModelIndex(SpatialModel(revision=1, regions=regions))
    for x, y in points + points[::-1]:  # each asked twice: the second from memory
        assert index.region_of(x, y) == region_of(regions, x, y)
        assert len(index._regions_at) <= REGIONS_AT_KEPT
