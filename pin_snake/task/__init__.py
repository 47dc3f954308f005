"""The application of Ch. 2: the wing-box bay, its fasteners, reach and design."""
