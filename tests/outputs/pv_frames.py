# pvpython part of check_paraview.py: loads every frame of a series in the three XDMF readers
# and checks one cell per grain and the radius and S point arrays. Usage: pvpython
# pv_frames.py SERIES.xmf N_GRAINS; exit status 1 with one line per failure.
import sys
import paraview.simple as pv
series, n = sys.argv[1], int(sys.argv[2])
bad = 0
for name in ("Xdmf3ReaderS", "Xdmf3ReaderT", "XDMFReader"):
    key = "FileNames" if name == "XDMFReader" else "FileName"
    r = getattr(pv, name)(**{key: [series]})
    r.UpdatePipelineInformation()
    times = list(r.TimestepValues)
    if len(times) < 2:
        print("%s: %d time steps" % (name, len(times))); bad += 1
    for t in times:
        r.UpdatePipeline(t)
        info = r.GetDataInformation()
        arrays = [r.PointData[k].Name for k in range(len(r.PointData))]
        if info.GetNumberOfPoints() != n or info.GetNumberOfCells() != n:
            print("%s t=%g: %d points, %d cells, expected %d of each"
                  % (name, t, info.GetNumberOfPoints(), info.GetNumberOfCells(), n)); bad += 1
        if "radius" not in arrays or "S" not in arrays:
            print("%s t=%g: point arrays %s lack radius or S" % (name, t, arrays)); bad += 1
    print("%s: %d frames checked" % (name, len(times)))
sys.exit(1 if bad else 0)
