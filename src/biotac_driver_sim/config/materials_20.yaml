# The 20 flat materials of the real BioTac_slide_20_50 dataset (schema_version 1), explored
# with the dataset's protocol: one fingertip pressed lightly on the flat sample and slid
# across it (protocol: flat_slide; docs/simulator.md gives force, speed and duration).
#
# Names are the dataset's own (material index in brackets). The values are typical
# physical magnitudes of each kind of material, not measurements of the samples (those
# are not published) and not fitted to the recordings; docs/simulator.md says field by
# field where they come from:
#   surface.components   the material's structure size: weave or yarn pitch, loop,
#                        mesh, cell or bead size, embossing or grain spacing
#   surface.roughness_um typical RMS roughness of such a surface (textiles and foams
#                        tens of um, paper and board a few um, polished plastic and
#                        rolled metal sheet below 1 um)
#   friction             silicone (BioTac skin) on the material: soft rubbery and
#                        coated surfaces 0.8-1.1, textiles and paper 0.4-0.7, hard
#                        plastics and metal 0.25-0.45
#   compliance_mm_per_n  indentation per newton of a 5-10 mm layer of the material under
#                        a fingertip: foams and piles 1-6, cork 0.3, boards and plastics
#                        <= 0.05, metal 0.005
#   creep_fraction       how far the compliance grows within a few seconds under a held
#                        light load (short-term viscoelastic creep over the instantaneous
#                        compliance; typical magnitudes of the material kind): flexible
#                        PU foams and fibre assemblies (felt, terry, woven cotton, mesh)
#                        0.3, closed-cell EVA 0.2, PU-coated fake leather 0.15, EPS, cork
#                        and polypropylene 0.1, paper 0.05, wood and fibre board 0.03,
#                        steel 0; set once from those ranges, not fitted to the recordings
#   thermal_effusivity   sqrt(k rho c) from handbook conductivity, density and heat
#                        capacity of the bulk material (air-filled textiles and foams
#                        30-150, paper ~250, wood ~400, polypropylene ~600, steel ~7500)
# role: the odd-numbered materials are "prior" and the even-numbered "new"; the sensor
# calibration of the flat-slide protocol was fitted on the odd ones only.
schema_version: 1
protocol: flat_slide
objects:
  - name: Carpet net
    role: prior
    description: "[1] open synthetic carpet mesh, coarse knots"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 3.0, amplitude_um: 150}, {period_mm: 1.0, amplitude_um: 40}]
      roughness_um: 40
      spectral_slope: 2.0
      correlation_length_mm: 0.5
      anisotropy: 0.5
    friction: {static: 0.7, kinetic: 0.55, stick_slip: 0.4}
    compliance_mm_per_n: 1.0
    creep_fraction: 0.3
    thermal_effusivity: 100
  - name: Cotton
    role: new
    description: "[2] woven cotton fabric"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.4, amplitude_um: 30}]
      roughness_um: 20
      spectral_slope: 2.0
      correlation_length_mm: 0.2
      anisotropy: 0.6
    friction: {static: 0.6, kinetic: 0.5, stick_slip: 0.2}
    compliance_mm_per_n: 1.0
    creep_fraction: 0.3
    thermal_effusivity: 120
  - name: Bath towel
    role: prior
    description: "[3] cotton terry towel, loop pile"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 1.5, amplitude_um: 100}]
      roughness_um: 60
      spectral_slope: 1.8
      correlation_length_mm: 0.5
    friction: {static: 0.65, kinetic: 0.55, stick_slip: 0.2}
    compliance_mm_per_n: 4.0
    creep_fraction: 0.3
    thermal_effusivity: 70
  - name: Leather fake
    role: new
    description: "[4] PU-coated fabric with embossed grain"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.5, amplitude_um: 15}]
      roughness_um: 8
      spectral_slope: 2.5
      correlation_length_mm: 0.3
      patchiness: 0.3
    friction: {static: 1.0, kinetic: 0.8, stick_slip: 0.5}
    compliance_mm_per_n: 0.3
    creep_fraction: 0.15
    thermal_effusivity: 400
  - name: Polypropileno
    role: prior
    description: "[5] textured polypropylene sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.8, amplitude_um: 8}]
      roughness_um: 4
      spectral_slope: 2.5
      correlation_length_mm: 0.5
    friction: {static: 0.5, kinetic: 0.4, stick_slip: 0.4}
    compliance_mm_per_n: 0.03
    creep_fraction: 0.1
    thermal_effusivity: 600
  - name: Felt
    role: new
    description: "[6] non-woven wool felt"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 30
      spectral_slope: 1.5
      correlation_length_mm: 0.1
    friction: {static: 0.7, kinetic: 0.6, stick_slip: 0.1}
    compliance_mm_per_n: 2.0
    creep_fraction: 0.3
    thermal_effusivity: 80
  - name: Soft material 2
    role: prior
    description: "[7] soft foamed sheet (unspecified)"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.5, amplitude_um: 10}]
      roughness_um: 12
      spectral_slope: 2.2
      correlation_length_mm: 0.3
    friction: {static: 1.0, kinetic: 0.8, stick_slip: 0.4}
    compliance_mm_per_n: 3.0
    creep_fraction: 0.3
    thermal_effusivity: 150
  - name: Paper 2
    role: new
    description: "[8] uncoated paper sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 4
      spectral_slope: 1.2
      correlation_length_mm: 0.05
    friction: {static: 0.5, kinetic: 0.42, stick_slip: 0.1}
    compliance_mm_per_n: 0.03
    creep_fraction: 0.05
    thermal_effusivity: 250
  - name: Polypropileno smooth
    role: prior
    description: "[9] smooth polypropylene sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 0.5
      spectral_slope: 2.5
      correlation_length_mm: 1.0
    friction: {static: 0.45, kinetic: 0.35, stick_slip: 0.5}
    compliance_mm_per_n: 0.02
    creep_fraction: 0.1
    thermal_effusivity: 600
  - name: Polypropylene thin
    role: new
    description: "[10] thin polypropylene film"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 1.0
      spectral_slope: 2.5
      correlation_length_mm: 1.0
    friction: {static: 0.45, kinetic: 0.35, stick_slip: 0.5}
    compliance_mm_per_n: 0.1
    creep_fraction: 0.1
    thermal_effusivity: 600
  - name: Soft material 1
    role: prior
    description: "[11] soft foamed sheet (unspecified)"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.8, amplitude_um: 15}]
      roughness_um: 15
      spectral_slope: 2.2
      correlation_length_mm: 0.4
    friction: {static: 1.0, kinetic: 0.8, stick_slip: 0.3}
    compliance_mm_per_n: 4.0
    creep_fraction: 0.3
    thermal_effusivity: 120
  - name: Cork
    role: new
    description: "[12] agglomerated cork board"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 1.5, amplitude_um: 30}]
      roughness_um: 30
      spectral_slope: 2.0
      correlation_length_mm: 0.3
      patchiness: 0.3
    friction: {static: 0.75, kinetic: 0.6, stick_slip: 0.3}
    compliance_mm_per_n: 0.3
    creep_fraction: 0.1
    thermal_effusivity: 120
  - name: Eva
    role: prior
    description: "[13] EVA foam sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.4, amplitude_um: 8}]
      roughness_um: 8
      spectral_slope: 2.4
      correlation_length_mm: 0.3
    friction: {static: 1.0, kinetic: 0.85, stick_slip: 0.4}
    compliance_mm_per_n: 1.5
    creep_fraction: 0.2
    thermal_effusivity: 90
  - name: Paper 1
    role: new
    description: "[14] coated paper sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 2
      spectral_slope: 1.5
      correlation_length_mm: 0.05
    friction: {static: 0.5, kinetic: 0.4, stick_slip: 0.2}
    compliance_mm_per_n: 0.03
    creep_fraction: 0.05
    thermal_effusivity: 250
  - name: Fiber board
    role: prior
    description: "[15] hardboard / MDF panel"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      roughness_um: 6
      spectral_slope: 1.8
      correlation_length_mm: 0.1
    friction: {static: 0.55, kinetic: 0.45, stick_slip: 0.2}
    compliance_mm_per_n: 0.02
    creep_fraction: 0.03
    thermal_effusivity: 390
  - name: Wood hard
    role: new
    description: "[16] planed hardwood, grain along the slide"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.3, amplitude_um: 5}, {period_mm: 3.0, amplitude_um: 10}]
      roughness_um: 5
      spectral_slope: 2.0
      correlation_length_mm: 0.3
      anisotropy: 0.6
    friction: {static: 0.5, kinetic: 0.4, stick_slip: 0.3}
    compliance_mm_per_n: 0.01
    creep_fraction: 0.03
    thermal_effusivity: 420
  - name: Styrofoam
    role: prior
    description: "[17] expanded polystyrene, fused beads"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 3.0, amplitude_um: 40}]
      roughness_um: 25
      spectral_slope: 2.0
      correlation_length_mm: 0.5
    friction: {static: 0.6, kinetic: 0.5, stick_slip: 0.3}
    compliance_mm_per_n: 0.8
    creep_fraction: 0.1
    thermal_effusivity: 30
  - name: Sponge soft
    role: new
    description: "[18] soft open-cell sponge"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.8, amplitude_um: 50}]
      roughness_um: 40
      spectral_slope: 2.0
      correlation_length_mm: 0.4
    friction: {static: 1.1, kinetic: 0.9, stick_slip: 0.3}
    compliance_mm_per_n: 6.0
    creep_fraction: 0.3
    thermal_effusivity: 40
  - name: Foam
    role: prior
    description: "[19] polyurethane foam"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 0.5, amplitude_um: 30}]
      roughness_um: 30
      spectral_slope: 2.0
      correlation_length_mm: 0.3
    friction: {static: 1.0, kinetic: 0.85, stick_slip: 0.3}
    compliance_mm_per_n: 4.0
    creep_fraction: 0.3
    thermal_effusivity: 40
  - name: Metal
    role: new
    description: "[20] rolled steel sheet"
    geometry: {shape: flat, grasp_width_mm: 100}
    surface:
      components: [{period_mm: 1.0, amplitude_um: 1}]
      roughness_um: 0.5
      spectral_slope: 2.5
      correlation_length_mm: 1.0
      anisotropy: 0.8
    friction: {static: 0.4, kinetic: 0.28, stick_slip: 0.7}
    compliance_mm_per_n: 0.005
    creep_fraction: 0
    thermal_effusivity: 7500
