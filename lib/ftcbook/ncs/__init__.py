"""The disturbance-decoupled FDI observer of chapter 3 (Zheng, Fang, Wang & Li): the delayed-output
observer, eigenstructure decoupling, H-infinity model matching, the example and its studies."""
