# Bad options on the command line: refused before any file is created.
CASES = [
    dict(name="misspelt_wetpack", args=["{small}", "-packing_porosty", "0.4"],
         pattern=r"unknown option -packing_porosty .did you mean -packing_porosity"),
    dict(name="choice", args=["{small}", "-bridge_rupture", "sometimes"],
         pattern=r"-bridge_rupture: unknown value"),
]
