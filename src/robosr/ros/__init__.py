"""robosr on ROS 2 and on GSR-bench's topic protocol (the ``ros`` extra).

``protocol`` (topics, payloads), ``transport`` (the seam) with ``rosbridge``
(WebSocket, client and server) and ``rclpy_transport`` (ROS 2 wheels);
``sim`` (the simulator node over an Environment), ``env`` (the agent side as
an Environment), ``episode`` (the runner's protocol over any Environment),
``agent_node``, ``harness`` (both nodes for ``robosr bench gsr --env ros``) and
``skills`` (the JSON skill interface).  Nothing here is imported by the core.
"""
