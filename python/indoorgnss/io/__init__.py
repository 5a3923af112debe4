"""File formats: IF sample recordings (``ifdata``: ``open_if``, ``IfSource``), their sample layouts
(``sample_format``) and ION GNSS SDR metadata (``ion_metadata``), the interface every sample stream offers
the receivers (``sources.SampleSource``); the observation table (``observations``), RINEX observation and
navigation files (``rinex_obs``, ``rinex_nav``), u-blox UBX (``ubx``), trajectories (``trajectory``,
``trajectory_formats``: CSV, KML, GeoJSON, NMEA), every table's columns and the checker its producers
call (``schema``), TOML files (``toml_file``) and atomic output (``atomic``)."""
