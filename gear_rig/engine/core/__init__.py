"""The engine's core: the per-sample pipeline inputs -> scan -> outputs -> sensors, and what it runs on.

  reduction   modal truncation with static correction, first-order-hold discretisation (ReducedModel, DiscreteSystem)
  schedule    the speed-dependent gyroscopic systems on a speed grid, built ahead of a run-up
  inputs      the input columns of a block: unbalance, transmission error, load torque, acceleration, faults
  kernels     the diagonal modal scan and the input kernel (numba); scan: its numpy fallback
  outputs     the output rows: ideal channels, sensors' physical signals, observed mesh and encoder rows
  selection   outputs on demand: the channels asked for, and what that leaves to compute
  products    the output product of the kept rows, in BLAS calls of one fixed width
  columns     the block's columns that are not product rows: kinematics, drive torque, encoders
  shared      what the engines of one model share in a process: reductions, systems, start states
  pipeline    the second thread that computes a chunk's outputs while the next chunk is scanned
  unit        the unit and its day: the instance's variability applied to the model and the run
  start_state the periodic steady state a run starts from
  engine      `Engine`: set-up, stepping, commands, faults (the one public entry point, gear_rig.engine.Engine);
              output_stage and bearing_forces hold two parts of the class (a chunk's outputs, a block's bearing
              forces)

May import every room below it (base, faults, mesh, bearings, drive, sensors) and gear_rig.model. Must not import:
gear_rig.analysis is allowed but nothing above the engine (recording, ROS, CLI). Nothing in the other rooms imports
the core.
"""
