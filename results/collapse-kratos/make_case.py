"""A plane column collapse for Kratos MPM: column d0 x h0 on a no-slip floor
against a smooth wall, Mohr-Coulomb phi = 30, psi = 0, from zero stress;
implicit Newmark (Kratos MPM's own granular-flow setting), or with
--explicit its explicit MUSL, which loses its points (README.md).

    python3 make_case.py A OUT [DT] [--explicit] [--floor MU [--penalty K]] [--phi DEG] [--width W]
                         [--E PA] [--nu NU] [--rho KG_M3] [--rough-wall]
        # DT 1e-3 s (implicit) or 5e-5 s (explicit); --floor: a slip floor with
        # Coulomb friction MU (Kratos' penalty on the tangential slip, K) in
        # place of the no-slip one; --phi: the friction angle (30); --width:
        # the grid's length past the column, in d0 (sized for Lube's run-out);
        # --E, --nu, --rho: the elastic constants and density (0.84 MPa, 0.3,
        # 2650); --rough-wall: the wall's nodes held both ways (no-slip)
"""
import json, math, sys, os
explicit = "--explicit" in sys.argv
rough_wall = "--rough-wall" in sys.argv
args = [x for x in sys.argv[1:] if x not in ("--explicit", "--rough-wall")]
def option(name, default):
    if name not in args:
        return default
    k = args.index(name); value = float(args[k + 1]); del args[k:k + 2]
    return value
floor_mu, penalty = option("--floor", None), option("--penalty", 1e9)
phi, width = option("--phi", 30.0), option("--width", None)
E, nu, rho, psi = option("--E", 0.84e6), option("--nu", 0.3), option("--rho", 2650.0), 0.0
a = float(args[0]); out = os.path.abspath(args[1]); dt = float(args[2]) if len(args) > 2 else (5e-5 if explicit else 1e-3)
h = 0.005; d0 = 0.1; h0 = a * d0
W = d0 + round(((2.5 * 1.9 * max(a, 1) ** (2/3) + 1.0) if width is None else width) * d0 / h) * h
H = h0 + 0.05
end = max(1.0, 8.0 * math.sqrt(h0 / 9.81))
os.makedirs(out, exist_ok=True)
def grid(x0, y0, nx, ny, first_node=1, first_el=1):
    nodes, els = [], []
    idx = {}
    k = first_node
    for j in range(ny + 1):
        for i in range(nx + 1):
            idx[(i, j)] = k; nodes.append((k, x0 + i * h, y0 + j * h)); k += 1
    e = first_el
    for j in range(ny):
        for i in range(nx):
            els.append((e, idx[(i, j)], idx[(i+1, j)], idx[(i+1, j+1)], idx[(i, j+1)])); e += 1
    return nodes, els
def sub(f, name, nodes, els, conds=()):
    f.write(f"Begin SubModelPart {name}\n  Begin SubModelPartNodes\n")
    for n in nodes: f.write(f"    {n}\n")
    f.write("  End SubModelPartNodes\n  Begin SubModelPartElements\n")
    for e in els: f.write(f"    {e}\n")
    f.write("  End SubModelPartElements\n  Begin SubModelPartConditions\n")
    for c in conds: f.write(f"    {c}\n")
    f.write("  End SubModelPartConditions\nEnd SubModelPart\n")
def mdpa(path, nodes, els, kind, parts, lines=()):
    """An .mdpa of `nodes` and `els` (elements of `kind`) and its sub-model
    parts, (name, node ids, element ids) each."""
    with open(path, "w") as f:
        f.write("Begin ModelPartData\nEnd ModelPartData\nBegin Properties 0\nEnd Properties\nBegin Nodes\n")
        for k, x, y in nodes: f.write(f"{k} {x:.12f} {y:.12f} 0.0\n")
        f.write(f"End Nodes\nBegin Elements {kind}\n")
        for e in els: f.write(f"{e[0]} 0 {e[1]} {e[2]} {e[3]} {e[4]}\n")
        f.write("End Elements\n")
        if lines:
            f.write("Begin Conditions LineCondition2D2N\n")
            for c in lines: f.write(f"{c[0]} 0 {c[1]} {c[2]}\n")
            f.write("End Conditions\n")
        for part in parts: sub(f, *part)
bn, be = grid(0.0, 0.0, round(d0 / h), round(h0 / h))
mdpa(f"{out}/collapse_Body.mdpa", bn, be, "MPMUpdatedLagrangian2D4N",
     [("Column", [n[0] for n in bn], [e[0] for e in be])])
pad = 2  # cells of grid beyond the floor and the wall: a point that strays past them stays found
gn, ge = grid(-pad * h, -pad * h, round(W / h) + pad, round(H / h) + pad, first_node=len(bn) + 1, first_el=len(be) + 1)
left = [k for k, x, y in gn if x < 1e-12 and y > 1e-12]
if floor_mu is None:
    bottom = [k for k, x, y in gn if y < 1e-12]
    mdpa(f"{out}/collapse_Grid.mdpa", gn, ge, "Element2D4N",
         [("Grid", [n[0] for n in gn], [e[0] for e in ge]), ("Bottom", bottom, []), ("Left", left, [])])
else:
    # the floor row slips (line conditions, outward normal -y), the pad below it is held
    bottom = [k for k, x, y in gn if y < -1e-12]
    row = sorted((x, k) for k, x, y in gn if abs(y) < 1e-12)
    lines = [(i + 1, row[i][1], row[i + 1][1]) for i in range(len(row) - 1)]
    mdpa(f"{out}/collapse_Grid.mdpa", gn, ge, "Element2D4N",
         [("Grid", [n[0] for n in gn], [e[0] for e in ge]), ("Bottom", bottom, []), ("Left", left, []),
          ("Floor", [k for _, k in row], [], [c[0] for c in lines])], lines)
mat = {"properties": [{"model_part_name": "Initial_MPM_Material.Column", "properties_id": 1, "Material": {
    "constitutive_law": {"name": "HenckyMCPlasticPlaneStrain2DLaw"},
    "Variables": {"THICKNESS": 1.0, "MATERIAL_POINTS_PER_ELEMENT": 4, "DENSITY": rho, "YOUNG_MODULUS": E,
                  "POISSON_RATIO": nu, "COHESION": 0.0, "INTERNAL_FRICTION_ANGLE": math.radians(phi),
                  "INTERNAL_DILATANCY_ANGLE": math.radians(psi)}, "Tables": {}}}]}
json.dump(mat, open(f"{out}/ParticleMaterials.json", "w"), indent=2)
fix = lambda part, c: {"python_module": "assign_vector_variable_process", "kratos_module": "KratosMultiphysics",
    "Parameters": {"model_part_name": f"Background_Grid.{part}", "variable_name": "DISPLACEMENT",
                   "constrained": c, "value": [0.0, 0.0, 0.0], "interval": [0.0, "End"]}}
pp = {"problem_data": {"problem_name": "collapse", "parallel_type": "OpenMP", "echo_level": 0, "start_time": 0.0, "end_time": end},
  "solver_settings": {"solver_type": "Dynamic", "model_part_name": "MPM_Material", "domain_size": 2, "echo_level": 0,
    **({"analysis_type": "linear", "time_integration_method": "explicit", "scheme_type": "forward_euler",
        "stress_update": "musl", "compressible": True} if explicit else
       {"analysis_type": "non_linear", "time_integration_method": "implicit", "scheme_type": "newmark",
        "convergence_criterion": "residual_criterion", "displacement_relative_tolerance": 1e-4,
        "displacement_absolute_tolerance": 1e-9, "residual_relative_tolerance": 1e-4, "residual_absolute_tolerance": 1e-9,
        "max_iteration": 20, "linear_solver_settings": {"solver_type": "LinearSolversApplication.sparse_lu", "scaling": False}}),
    "model_import_settings": {"input_type": "mdpa", "input_filename": f"{out}/collapse_Body"},
    "material_import_settings": {"materials_filename": f"{out}/ParticleMaterials.json"},
    "time_stepping": {"time_step": dt},
    "problem_domain_sub_model_part_list": ["Column", "Grid"],
    "processes_sub_model_part_list": ["Bottom", "Left"] + ([] if floor_mu is None else ["Floor"]),
    **({} if floor_mu is None else {"auxiliary_variables_list": ["NORMAL"]}),
    "grid_model_import_settings": {"input_type": "mdpa", "input_filename": f"{out}/collapse_Grid"},
    "pressure_dofs": False},
  "processes": {"constraints_process_list": [fix("Bottom", [True, True, True]), fix("Left", [True, rough_wall, True])] + ([] if floor_mu is None else [
      {"python_module": "apply_mpm_slip_boundary_process", "kratos_module": "KratosMultiphysics.MPMApplication",
       "process_name": "ApplyMPMSlipBoundaryProcess",
       "Parameters": {"model_part_name": "Background_Grid.Floor", "friction_coefficient": floor_mu,
                      "tangential_penalty_coefficient": penalty if floor_mu > 0 else 0.0}}]),
    "loads_process_list": [], "list_other_processes": [],
    "gravity": [{"python_module": "assign_gravity_to_material_point_process", "kratos_module": "KratosMultiphysics.MPMApplication",
                 "process_name": "AssignGravityToMaterialPointProcess",
                 "Parameters": {"model_part_name": "MPM_Material", "variable_name": "MP_VOLUME_ACCELERATION", "modulus": 9.81, "direction": [0.0, -1.0, 0.0]}}]},
  "output_processes": {}}
json.dump(pp, open(f"{out}/ProjectParameters.json", "w"), indent=2)
print(out, "W", W, "H", H, "end", end, "mp", 4 * len(be))
