"""The LAMMPS input templates of lmpnet (``*.lmp``), shipped inside the wheel."""
