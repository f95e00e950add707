"""Planners (scene -> Plan) and the controller that turns a Plan into steering and acceleration."""
