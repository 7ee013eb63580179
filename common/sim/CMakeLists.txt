# avf_sim: the simulated surgeon of sim-operator (issue 7) in its parts (the plan of
# Tasks 1-3, the reference motion and hand impedance, tremor/drift/aim, perception, the
# muscle drive), composed by SimulatedSurgeon, and the trial runner sim-operator's main
# drives. A pure core: no DDS.
avf_lib(sim
  SOURCES src/params.cpp src/plan.cpp src/motion.cpp src/noise.cpp src/perception.cpp src/muscle.cpp
          src/surgeon.cpp src/operator_params.cpp src/trial_runner.cpp
  PUBLIC avf_path avf_core)
