"""Files in and out, and the signals they carry: OpenSim storage (.mot/.sto), TRC and C3D
markers, EMG exports and their processing, filtering and sampling checks, text/TOML readers that
name the file and line of an error, figures (matplotlib, no display), run folders written all or
nothing, progress lines. Knows no model: may import only ``errors`` and ``names``."""
