# YADE entry script rendered by the DEM cross-validation workbench (engine adapter "yade").
# Run as: yade -jN -n -x run.py in the run directory, stdin /dev/null. It runs on YADE's
# own Python (Debian's /usr/bin/python3), not the workbench's: the driver yade_driver.py beside it
# does the run, on the numbers (SI) in yade_input.json.
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.getcwd())
import yade_driver  # noqa: E402

yade_driver.main(globals(), 'yade_input.json')
