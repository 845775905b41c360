"""Variability within one unit (docs/variability.md): the rig file's `variability` section (`spec`), what an instance
seed fixes (`instance`: residual unbalance after ISO 21940-11 in `unbalance`, the coupling's misalignment, probe-track
runout, bearing clearances), what a run seed fixes (`run`: oil temperature over the run, set-point offsets and
wander), what the oil temperature does (`oil`), and the model of one instance on one day (`apply`)."""

from gear_rig.model.variability.instance import Instance, TrackRunout, bearing_quality_seed, draw_instance
from gear_rig.model.variability.run import RunConditions, Wander, draw_run
from gear_rig.model.variability.spec import Variability, check_variability, parse_variability

__all__ = ["Instance", "RunConditions", "TrackRunout", "Variability", "Wander", "bearing_quality_seed",
           "check_variability", "draw_instance", "draw_run", "parse_variability"]
