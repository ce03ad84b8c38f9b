"""ROS 2 bags without ROS: ``sharewalk export`` and ``sharewalk replay`` (the extra ``ros``).

* :mod:`sharewalk.ros.messages`: the standard messages (``rosbags``' ROS 2 Jazzy type
  store), the frames of REP-105, the units of REP-103 and the fixed epoch of the stamps;
* :mod:`sharewalk.ros.export`: a run folder (or an experiment's kept runs) as an MCAP
  file or a rosbag2 folder, and the topics they hold;
* :mod:`sharewalk.ros.replay`: a strategy run offline over a bag's odometry, with the
  thesis's metrics; a bag of ``export`` round-trips to the commands that were applied.

Importing this package imports nothing heavy; ``rosbags`` and ``mcap`` are imported by
the functions that use them.
"""
