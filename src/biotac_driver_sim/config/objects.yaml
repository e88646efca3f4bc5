# Object library of the simulated Shadow Hand (schema_version 1).
#
# Every object is described by PHYSICAL parameters only; the simulator derives all
# signals from them (docs/simulator.md explains each field and how to add objects).
#
#   role                 prior | new (default new): which task of the paper it belongs to
#   geometry.shape       sphere | cylinder (need radius_mm) | flat | edged (need
#                        edge_radius_mm); grasp_width_mm is the grasp aperture
#                        (default 2 x radius for spheres and cylinders)
#   surface.components   dominant spatial periods: period_mm, amplitude_um (peak height)
#   surface.roughness_um broadband RMS height; spectral_slope: PSD ~ (1+(k l)^2)^(-slope/2)
#                        with l = correlation_length_mm (default 1)
#   surface.anisotropy   0 isotropic .. 1 ideal grating (periods seen along the slide
#                        direction grow as the orientation turns); patchiness 0 uniform
#                        .. 1 strongly region-dependent texture amplitude
#   friction             static / kinetic Coulomb coefficients of BioTac silicone skin on
#                        the surface; stick_slip 0..1 propensity for stick-slip
#   compliance_mm_per_n  surface compliance (indentation per newton)
#   thermal_effusivity   J m^-2 K^-1 s^-1/2 (foam ~50, plastic ~500, water-rich ~1500,
#                        steel ~14000, aluminium ~24000)
#
# The similarity structure follows Fig. 4 of Kaboli et al.: red and yellow ball nearly
# alike; rough ball, spongy ball, rough star, toothbrush and floor brush close; metal
# ruler and spray close; soap near apple and orange; pine-apple ball, string ball and
# paper box distinct.
schema_version: 1
objects:
  # ---- the 10 prior objects: spheres held in the palm --------------------------------
  - name: red ball
    role: prior
    description: smooth rubber ball
    geometry: {shape: sphere, radius_mm: 35}
    surface: {roughness_um: 1.5, spectral_slope: 2.6, correlation_length_mm: 1.0}
    friction: {static: 1.0, kinetic: 0.75, stick_slip: 0.6}
    compliance_mm_per_n: 0.5
    thermal_effusivity: 500
  - name: yellow ball
    role: prior
    description: smooth rubber ball, almost the same surface as the red one
    geometry: {shape: sphere, radius_mm: 35}
    surface: {roughness_um: 2.6, spectral_slope: 2.6, correlation_length_mm: 1.0}
    friction: {static: 0.95, kinetic: 0.68, stick_slip: 0.35}
    compliance_mm_per_n: 0.5
    thermal_effusivity: 500
  - name: rough ball
    role: prior
    description: rubber ball with a dense pattern of small bumps
    geometry: {shape: sphere, radius_mm: 35}
    surface:
      components: [{period_mm: 0.8, amplitude_um: 15}]
      roughness_um: 25
      spectral_slope: 2.2
      correlation_length_mm: 0.6
    friction: {static: 1.0, kinetic: 0.8, stick_slip: 0.4}
    compliance_mm_per_n: 0.6
    thermal_effusivity: 500
  - name: orange
    role: prior
    description: orange; dimpled peel
    geometry: {shape: sphere, radius_mm: 38}
    surface:
      components: [{period_mm: 1.5, amplitude_um: 20}]
      roughness_um: 7
      spectral_slope: 3.0
      correlation_length_mm: 0.8
      patchiness: 0.2
    friction: {static: 0.8, kinetic: 0.65, stick_slip: 0.1}
    compliance_mm_per_n: 1.0
    thermal_effusivity: 1500
  - name: apple
    role: prior
    description: apple; smooth waxy skin
    geometry: {shape: sphere, radius_mm: 38}
    surface:
      components: [{period_mm: 2.5, amplitude_um: 3}]
      roughness_um: 1.0
      spectral_slope: 3.0
      correlation_length_mm: 1.5
    friction: {static: 0.45, kinetic: 0.38, stick_slip: 0.05}
    compliance_mm_per_n: 0.3
    thermal_effusivity: 1500
  - name: colorful ball
    role: prior
    description: smooth plastic ball with a non-uniform printed surface
    geometry: {shape: sphere, radius_mm: 36}
    surface:
      components: [{period_mm: 4.0, amplitude_um: 5}]
      roughness_um: 3.5
      spectral_slope: 2.3
      correlation_length_mm: 0.7
      patchiness: 0.5
    friction: {static: 0.65, kinetic: 0.45, stick_slip: 0.3}
    compliance_mm_per_n: 0.4
    thermal_effusivity: 500
  - name: spongy ball
    role: prior
    description: rough spherical sponge
    geometry: {shape: sphere, radius_mm: 40}
    surface:
      components: [{period_mm: 1.6, amplitude_um: 60}]
      roughness_um: 20
      spectral_slope: 2.2
      correlation_length_mm: 0.5
    friction: {static: 1.2, kinetic: 0.9, stick_slip: 0.4}
    compliance_mm_per_n: 4.0
    thermal_effusivity: 100
  - name: pine-apple ball
    role: prior
    description: ball with large pyramidal bumps arranged like a pine-apple skin
    geometry: {shape: sphere, radius_mm: 40}
    surface:
      components: [{period_mm: 5.0, amplitude_um: 250}, {period_mm: 2.5, amplitude_um: 80}]
      roughness_um: 10
      spectral_slope: 2.5
      correlation_length_mm: 1.0
      patchiness: 0.3
    friction: {static: 0.9, kinetic: 0.7, stick_slip: 0.3}
    compliance_mm_per_n: 0.4
    thermal_effusivity: 500
  - name: string ball
    role: prior
    description: ball wound from string; ridged and fibrous
    geometry: {shape: sphere, radius_mm: 35}
    surface:
      components: [{period_mm: 1.0, amplitude_um: 60}]
      roughness_um: 12
      spectral_slope: 1.8
      correlation_length_mm: 0.3
      anisotropy: 0.7
    friction: {static: 1.1, kinetic: 0.7, stick_slip: 0.8}
    compliance_mm_per_n: 0.7
    thermal_effusivity: 150
  - name: mirror ball
    role: prior
    description: ball covered with small flat mirror tiles
    geometry: {shape: sphere, radius_mm: 40}
    surface:
      components: [{period_mm: 10.0, amplitude_um: 30}]
      roughness_um: 0.3
      spectral_slope: 2.6
      correlation_length_mm: 1.0
    friction: {static: 0.5, kinetic: 0.3, stick_slip: 0.9}
    compliance_mm_per_n: 0.02
    thermal_effusivity: 1400
  # ---- the 12 new objects: complex shapes held by three fingers ------------------------
  - name: soft sponge
    role: new
    description: very soft open-pore kitchen sponge
    geometry: {shape: flat, grasp_width_mm: 60}
    surface:
      components: [{period_mm: 0.6, amplitude_um: 40}]
      roughness_um: 40
      spectral_slope: 2.0
      correlation_length_mm: 0.4
    friction: {static: 1.2, kinetic: 0.9, stick_slip: 0.3}
    compliance_mm_per_n: 6.0
    thermal_effusivity: 40
  - name: memory sponge
    role: new
    description: memory foam block; fine non-uniform cells
    geometry: {shape: flat, grasp_width_mm: 60}
    surface:
      components: [{period_mm: 1.5, amplitude_um: 25}]
      roughness_um: 6
      spectral_slope: 3.0
      correlation_length_mm: 0.8
      patchiness: 0.4
    friction: {static: 0.9, kinetic: 0.75, stick_slip: 0.1}
    compliance_mm_per_n: 2.0
    thermal_effusivity: 60
  - name: toothbrush
    role: new
    description: toothbrush; tufts of bristles in rows
    geometry: {shape: edged, edge_radius_mm: 4, grasp_width_mm: 20}
    surface:
      components: [{period_mm: 1.0, amplitude_um: 30}]
      roughness_um: 20
      spectral_slope: 2.0
      correlation_length_mm: 0.5
      anisotropy: 0.5
      patchiness: 0.5
    friction: {static: 0.6, kinetic: 0.4, stick_slip: 0.6}
    compliance_mm_per_n: 1.5
    thermal_effusivity: 200
  - name: floor brush
    role: new
    description: floor brush; dense coarse bristles
    geometry: {shape: flat, grasp_width_mm: 60}
    surface:
      components: [{period_mm: 3.0, amplitude_um: 100}]
      roughness_um: 20
      spectral_slope: 1.8
      correlation_length_mm: 0.6
      anisotropy: 0.4
    friction: {static: 0.7, kinetic: 0.5, stick_slip: 0.6}
    compliance_mm_per_n: 2.5
    thermal_effusivity: 200
  - name: rough star
    role: new
    description: star-shaped rubber toy with a rough non-uniform surface
    geometry: {shape: edged, edge_radius_mm: 3, grasp_width_mm: 70}
    surface:
      components: [{period_mm: 1.2, amplitude_um: 25}]
      roughness_um: 25
      spectral_slope: 2.2
      correlation_length_mm: 0.6
      patchiness: 0.4
    friction: {static: 0.9, kinetic: 0.7, stick_slip: 0.3}
    compliance_mm_per_n: 0.8
    thermal_effusivity: 500
  - name: soap
    role: new
    description: bar of soap; smooth and slippery
    geometry: {shape: flat, grasp_width_mm: 55}
    surface:
      components: [{period_mm: 2.0, amplitude_um: 6}]
      roughness_um: 1.5
      spectral_slope: 3.0
      correlation_length_mm: 1.2
    friction: {static: 0.42, kinetic: 0.35, stick_slip: 0.05}
    compliance_mm_per_n: 0.25
    thermal_effusivity: 900
  - name: spray
    role: new
    description: aluminium spray can with a painted label
    geometry: {shape: cylinder, radius_mm: 25}
    surface:
      components: [{period_mm: 1.5, amplitude_um: 2}]
      roughness_um: 1.2
      spectral_slope: 2.5
      correlation_length_mm: 1.0
    friction: {static: 0.35, kinetic: 0.27, stick_slip: 0.6}
    compliance_mm_per_n: 0.01
    thermal_effusivity: 12000
  - name: coffee capsule
    role: new
    description: ribbed aluminium coffee capsule
    geometry: {shape: cylinder, radius_mm: 18, grasp_width_mm: 37}
    surface:
      components: [{period_mm: 2.0, amplitude_um: 25}]
      roughness_um: 1.0
      spectral_slope: 2.5
      correlation_length_mm: 1.0
      anisotropy: 0.5
    friction: {static: 0.35, kinetic: 0.25, stick_slip: 0.5}
    compliance_mm_per_n: 0.05
    thermal_effusivity: 9000
  - name: paper box
    role: new
    description: cardboard box; fibrous paper surface
    geometry: {shape: flat, grasp_width_mm: 70}
    surface:
      roughness_um: 10
      spectral_slope: 1.2
      correlation_length_mm: 0.05
    friction: {static: 0.7, kinetic: 0.55, stick_slip: 0.0}
    compliance_mm_per_n: 0.1
    thermal_effusivity: 300
  - name: cream tube
    role: new
    description: squeezable plastic cream tube
    geometry: {shape: cylinder, radius_mm: 18}
    surface: {roughness_um: 2.0, spectral_slope: 2.5, correlation_length_mm: 1.0}
    friction: {static: 0.8, kinetic: 0.6, stick_slip: 0.3}
    compliance_mm_per_n: 1.5
    thermal_effusivity: 500
  - name: baby feeder
    role: new
    description: plastic baby bottle
    geometry: {shape: cylinder, radius_mm: 30}
    surface:
      components: [{period_mm: 5.0, amplitude_um: 10}]
      roughness_um: 2.2
      spectral_slope: 2.5
      correlation_length_mm: 1.0
    friction: {static: 0.75, kinetic: 0.58, stick_slip: 0.3}
    compliance_mm_per_n: 0.3
    thermal_effusivity: 500
  - name: metal ruler
    role: new
    description: steel ruler with an engraved millimetre scale
    geometry: {shape: flat, grasp_width_mm: 30}
    surface:
      components: [{period_mm: 1.0, amplitude_um: 4}]
      roughness_um: 0.8
      spectral_slope: 2.5
      correlation_length_mm: 1.0
      anisotropy: 0.9
    friction: {static: 0.35, kinetic: 0.25, stick_slip: 0.7}
    compliance_mm_per_n: 0.005
    thermal_effusivity: 14000
