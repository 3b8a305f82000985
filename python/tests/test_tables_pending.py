"""Without the library's columnar reader, an in-memory table is refused plainly."""

import pytest

import passreg


@pytest.mark.skipif(passreg._passreg.COLUMNAR, reason="the columnar reader is there")
def test_without_the_columnar_reader_tables_are_refused_plainly(data):
    with pytest.raises(passreg.InputError, match="^sensors: in-memory tables need"):
        passreg.read_sensors({"id": ["A"], "x": [0.0], "y": [0.0], "sigma_deg": [1.0]})
    with pytest.raises(passreg.InputError, match="^measurements: in-memory tables need"):
        passreg.estimate(data["paper"]["sensors"], {"scan": [1]})
