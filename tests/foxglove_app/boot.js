// Starts the App of @foxglove/studio-base as its web build did: a remote-file and a Foxglove WebSocket source, the
// settings in memory, and a layout store holding one layout, the one served as layout.json, under the id "fggrl".
// The page's own deep link (?ds=...&ds.url=...&layoutId=fggrl[&time=...]) says what to open; a test may name
// another layout file to serve as "fggrl" with ?layout=FILE.
(async () => {
  const { App, RemoteDataSourceFactory, FoxgloveWebSocketDataSourceFactory, initI18n, waitForFonts } = self;
  await waitForFonts();
  await initI18n();
  const layout = await (await fetch(new URLSearchParams(location.search).get("layout") || "layout.json")).json();
  const now = new Date().toISOString();
  const layouts = new Map([["fggrl", {
    id: "fggrl", name: "fggrl", permission: "CREATOR_WRITE",
    baseline: { data: layout, savedAt: now }, working: undefined, syncInfo: undefined,
  }]]);
  const layoutStorage = {
    list: async () => [...layouts.values()],
    get: async (_namespace, id) => layouts.get(id),
    put: async (_namespace, record) => { layouts.set(record.id, record); return record; },
    delete: async (_namespace, id) => { layouts.delete(id); },
    importLayouts: async () => {},
    migrateUnnamespacedLayouts: async () => {},
  };
  const settings = new Map(Object.entries({
    colorScheme: "dark", "telemetry.telemetryEnabled": false, "telemetry.crashReportingEnabled": false,
    "updates.enabled": false, launchPreference: "web", "ui.open-dialog-startup": false, hideSignInPrompt: true,
  }));
  const appConfiguration = {
    get: (key) => settings.get(key),
    set: async (key, value) => { settings.set(key, value); },
    addChangeListener: () => {},
    removeChangeListener: () => {},
  };
  ReactDOM.render(React.createElement(App, {
    deepLinks: [location.href], appConfiguration, layoutStorage, extensionLoaders: [],
    dataSources: [new RemoteDataSourceFactory(), new FoxgloveWebSocketDataSourceFactory()],
    enableLaunchPreferenceScreen: false,
  }), document.getElementById("root"));
  self.fggrlBooted = true;
})().catch((error) => { self.fggrlBootError = String(error && error.stack || error); });
