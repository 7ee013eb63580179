# avf_path: the reference path (paper Sec. II-A): geometry and projection, the cubic
# B-spline and its fit to a demonstration, JSON, the path library on disk, the
# kinesthetic-teaching recorder, the task definitions and path-server's core. No DDS.
avf_lib(path
  SOURCES src/path.cpp src/path_bspline.cpp src/path_fit.cpp src/path_json.cpp
          src/library.cpp src/recorder.cpp src/tasks.cpp src/path_server_core.cpp
  PUBLIC avf_core)
